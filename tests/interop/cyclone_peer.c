#define _POSIX_C_SOURCE 200809L
/* nuno_cyclone_peer DOMAIN: a Cyclone DDS program (C API) built from ROS 2's message
   definitions (tests/interop/idl), not from nuno's idl/. It reads joint_states (15 NEXTAGE
   joints) and head-camera images from nuno-hal, moves the left arm with a JointTrajectory and
   watches joint_states follow. Exit 0 when all three work within 15 s. */
#include <stdio.h>
#include <time.h>
#include <stdlib.h>
#include <string.h>
#include <math.h>
#include "dds/dds.h"
#include "ros2_messages.h"

static double now_s(void) { struct timespec ts; clock_gettime(CLOCK_MONOTONIC, &ts); return ts.tv_sec + ts.tv_nsec * 1e-9; }

int main(int argc, char** argv) {
  int domain = argc > 1 ? atoi(argv[1]) : 0;
  dds_entity_t pp = dds_create_participant(domain, NULL, NULL);
  dds_qos_t* best_effort = dds_create_qos();
  dds_qset_reliability(best_effort, DDS_RELIABILITY_BEST_EFFORT, 0);
  dds_qset_history(best_effort, DDS_HISTORY_KEEP_LAST, 5);
  dds_qos_t* reliable = dds_create_qos();
  dds_qset_reliability(reliable, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_history(reliable, DDS_HISTORY_KEEP_LAST, 10);

  dds_entity_t js_topic = dds_create_topic(pp, &sensor_msgs_msg_dds__JointState__desc, "rt/nextage/joint_states", NULL, NULL);
  dds_entity_t js_reader = dds_create_reader(pp, js_topic, best_effort, NULL);
  dds_entity_t img_topic = dds_create_topic(pp, &sensor_msgs_msg_dds__Image__desc, "rt/nextage/head_camera/image_raw", NULL, NULL);
  dds_entity_t img_reader = dds_create_reader(pp, img_topic, best_effort, NULL);
  dds_entity_t traj_topic = dds_create_topic(pp, &trajectory_msgs_msg_dds__JointTrajectory__desc, "rt/nextage/larm/joint_trajectory", NULL, NULL);
  dds_entity_t traj_writer = dds_create_writer(pp, traj_topic, reliable, NULL);

  void* samples[1] = {NULL};
  dds_sample_info_t info[1];
  double larm0_before = NAN, larm0_after = NAN;
  int joint_states = 0, images = 0;
  double t0 = now_s();
  int sent = 0;
  while (now_s() - t0 < 15) {
    samples[0] = NULL;
    if (dds_take(js_reader, samples, info, 1, 1) > 0 && info[0].valid_data) {
      sensor_msgs_msg_dds__JointState_* js = samples[0];
      ++joint_states;
      if (joint_states == 1) {
        printf("joint_states: %u joints:", js->name_._length);
        for (uint32_t i = 0; i < js->name_._length; ++i) printf(" %s", js->name_._buffer[i]);
        printf("\n");
      }
      for (uint32_t i = 0; i < js->name_._length; ++i)
        if (strcmp(js->name_._buffer[i], "LARM_JOINT0") == 0) {
          if (isnan(larm0_before)) larm0_before = js->position_._buffer[i];
          larm0_after = js->position_._buffer[i];
        }
      dds_return_loan(js_reader, samples, 1);
    }
    samples[0] = NULL;
    if (dds_take(img_reader, samples, info, 1, 1) > 0 && info[0].valid_data) {
      sensor_msgs_msg_dds__Image_* img = samples[0];
      if (images++ == 0) printf("image: %ux%u %s step %u, %u bytes\n", img->width_, img->height_, img->encoding_, img->step_, img->data_._length);
      dds_return_loan(img_reader, samples, 1);
    }
    if (!sent && joint_states > 10) {
      dds_publication_matched_status_t st;
      dds_get_publication_matched_status(traj_writer, &st);
      if (st.current_count > 0) {
        dds_sleepfor(DDS_MSECS(300));
        trajectory_msgs_msg_dds__JointTrajectory_ t;
        memset(&t, 0, sizeof t);
        char* names[1] = {"LARM_JOINT0"};
        t.joint_names_._length = t.joint_names_._maximum = 1; t.joint_names_._buffer = names;
        trajectory_msgs_msg_dds__JointTrajectoryPoint_ p;
        memset(&p, 0, sizeof p);
        double pos[1] = {0.3};
        p.positions_._length = p.positions_._maximum = 1; p.positions_._buffer = pos;
        p.time_from_start_.sec_ = 1;
        t.points_._length = t.points_._maximum = 1; t.points_._buffer = &p;
        t.header_.frame_id_ = "";
        dds_write(traj_writer, &t);
        sent = 1;
        printf("sent a JointTrajectory LARM_JOINT0 -> 0.3 rad in 1 s (LARM_JOINT0 now %.4f)\n", larm0_after);
      }
    }
    if (sent && fabs(larm0_after - 0.3) < 0.01 && images > 0) break;
    dds_sleepfor(DDS_MSECS(1));
  }
  printf("received %d joint_states, %d images; LARM_JOINT0 %.4f -> %.4f\n", joint_states, images, larm0_before, larm0_after);
  dds_delete(pp);
  return (joint_states > 0 && images > 0 && fabs(larm0_after - 0.3) < 0.01) ? 0 : 1;
}
