#define _POSIX_C_SOURCE 200809L
/* nuno_cyclone_peer ROLE DOMAIN: a Cyclone DDS program (C API) built from ROS 2's message
   definitions and nuno's published layouts (tests/interop/idl), not from nuno's idl/. Each role
   is what another vendor's program would do with nuno's topics; it prints what it saw and
   exits 0 when all of it worked within its time limit, 1 otherwise.

     hal     against nuno-hal: joint_states (15 NEXTAGE joints), head-camera images,
             camera_info and robot_description (latched), and the left arm moved with a
             JointTrajectory, joint_states following it.
     skills  against nuno-hal, nuno-perception and nuno-skills: GraspCandidates read, a
             SkillRequest (PICK_PLACE between two of them) sent, its SkillResult received.
     camera  against nuno-perception alone: this program is the camera (camera_info, pose,
             images of a red square on the table), and reads the GraspCandidates it causes.
     images  640x480 rgb8 images at RATE Hz for SECONDS (arguments 3 and 4), best effort keep
             last 5 as ROS 2's camera drivers send them: the benchmark of large samples from
             another vendor (docs/benchmarks.md).
     listen  two subscriptions of joint_states for SECONDS (argument 3), one best effort and
             one RELIABLE, which cannot match nuno-hal's best-effort publisher: what
             `nuno topic info` must tell apart. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "dds/dds.h"
#include "nuno_messages.h"
#include "ros2_messages.h"

#define ROBOT "nextage"

static double now_s(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return ts.tv_sec + ts.tv_nsec * 1e-9;
}

/* ROS 2's presets (nuno's QoS profiles, docs/topics.md). */
static dds_qos_t* sensor_data_qos(void) {
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_BEST_EFFORT, 0);
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 5);
  return q;
}
static dds_qos_t* reliable_qos(int32_t depth) {
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, depth);
  return q;
}
static dds_qos_t* latched_qos(void) {
  dds_qos_t* q = reliable_qos(1);
  dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);
  return q;
}

static dds_entity_t reader(dds_entity_t pp, const dds_topic_descriptor_t* type, const char* name, dds_qos_t* qos) {
  dds_entity_t topic = dds_create_topic(pp, type, name, NULL, NULL);
  dds_entity_t r = dds_create_reader(pp, topic, qos, NULL);
  dds_delete_qos(qos);
  return r;
}
static dds_entity_t writer(dds_entity_t pp, const dds_topic_descriptor_t* type, const char* name, dds_qos_t* qos) {
  dds_entity_t topic = dds_create_topic(pp, type, name, NULL, NULL);
  dds_entity_t w = dds_create_writer(pp, topic, qos, NULL);
  dds_delete_qos(qos);
  return w;
}
static int matched(dds_entity_t w) {
  dds_publication_matched_status_t st;
  dds_get_publication_matched_status(w, &st);
  return st.current_count > 0;
}

/* Takes one valid sample into *sample (loaned; give it back with dds_return_loan). */
static int take_one(dds_entity_t r, void** sample) {
  dds_sample_info_t info;
  *sample = NULL;
  const dds_return_t n = dds_take(r, sample, &info, 1, 1);
  if (n > 0 && info.valid_data) return 1;
  if (n > 0) dds_return_loan(r, sample, 1);
  return 0;
}

static int hal_role(dds_entity_t pp) {
  dds_entity_t js_reader = reader(pp, &sensor_msgs_msg_dds__JointState__desc, "rt/" ROBOT "/joint_states", sensor_data_qos());
  dds_entity_t img_reader =
      reader(pp, &sensor_msgs_msg_dds__Image__desc, "rt/" ROBOT "/head_camera/image_raw", sensor_data_qos());
  dds_entity_t info_reader =
      reader(pp, &sensor_msgs_msg_dds__CameraInfo__desc, "rt/" ROBOT "/head_camera/camera_info", latched_qos());
  dds_entity_t urdf_reader = reader(pp, &std_msgs_msg_dds__String__desc, "rt/" ROBOT "/robot_description", latched_qos());
  dds_entity_t traj_writer =
      writer(pp, &trajectory_msgs_msg_dds__JointTrajectory__desc, "rt/" ROBOT "/larm/joint_trajectory", reliable_qos(10));

  double larm0_before = NAN, larm0_after = NAN;
  int joint_states = 0, images = 0, camera_info = 0, robot_description = 0, sent = 0;
  void* sample;
  for (const double t0 = now_s(); now_s() - t0 < 20;) {
    if (take_one(js_reader, &sample)) {
      sensor_msgs_msg_dds__JointState_* js = sample;
      if (joint_states++ == 0) {
        printf("joint_states: %u joints:", js->name_._length);
        for (uint32_t i = 0; i < js->name_._length; ++i) printf(" %s", js->name_._buffer[i]);
        printf("\n");
      }
      for (uint32_t i = 0; i < js->name_._length && i < js->position_._length; ++i)
        if (strcmp(js->name_._buffer[i], "LARM_JOINT0") == 0) {
          if (isnan(larm0_before)) larm0_before = js->position_._buffer[i];
          larm0_after = js->position_._buffer[i];
        }
      dds_return_loan(js_reader, &sample, 1);
    }
    if (take_one(img_reader, &sample)) {
      sensor_msgs_msg_dds__Image_* img = sample;
      if (images++ == 0)
        printf("image: %ux%u %s step %u, %u bytes\n", img->width_, img->height_, img->encoding_, img->step_,
               img->data_._length);
      dds_return_loan(img_reader, &sample, 1);
    }
    if (take_one(info_reader, &sample)) {
      sensor_msgs_msg_dds__CameraInfo_* ci = sample;
      if (camera_info++ == 0)
        printf("camera_info: %ux%u %s fx %.1f fy %.1f cx %.1f cy %.1f, frame %s\n", ci->width_, ci->height_,
               ci->distortion_model_, ci->k_[0], ci->k_[4], ci->k_[2], ci->k_[5], ci->header_.frame_id_);
      dds_return_loan(info_reader, &sample, 1);
    }
    if (take_one(urdf_reader, &sample)) {
      std_msgs_msg_dds__String_* s = sample;
      const char* robot = strstr(s->data_, "<robot");
      if (robot_description++ == 0)
        printf("robot_description: %zu bytes, %.26s\n", strlen(s->data_), robot ? robot : "(no <robot> element)");
      if (!robot) robot_description = 0;
      dds_return_loan(urdf_reader, &sample, 1);
    }
    if (!sent && joint_states > 10 && matched(traj_writer)) {
      dds_sleepfor(DDS_MSECS(300)); /* the HAL's reader sees the match too */
      trajectory_msgs_msg_dds__JointTrajectory_ t;
      memset(&t, 0, sizeof t);
      char* names[1] = {"LARM_JOINT0"};
      t.joint_names_._length = t.joint_names_._maximum = 1;
      t.joint_names_._buffer = names;
      trajectory_msgs_msg_dds__JointTrajectoryPoint_ p;
      memset(&p, 0, sizeof p);
      double position[1] = {0.3};
      p.positions_._length = p.positions_._maximum = 1;
      p.positions_._buffer = position;
      p.time_from_start_.sec_ = 1;
      t.points_._length = t.points_._maximum = 1;
      t.points_._buffer = &p;
      t.header_.frame_id_ = "";
      dds_write(traj_writer, &t);
      sent = 1;
      printf("sent a JointTrajectory LARM_JOINT0 -> 0.3 rad in 1 s (LARM_JOINT0 now %.4f)\n", larm0_after);
    }
    if (sent && fabs(larm0_after - 0.3) < 0.01 && images > 0 && camera_info > 0 && robot_description > 0) break;
    dds_sleepfor(DDS_MSECS(1));
  }
  printf("received %d joint_states, %d images, %d camera_info, %d robot_description; LARM_JOINT0 %.4f -> %.4f\n",
         joint_states, images, camera_info, robot_description, larm0_before, larm0_after);
  return joint_states > 0 && images > 0 && camera_info > 0 && robot_description > 0 && fabs(larm0_after - 0.3) < 0.01;
}

static double distance2(const geometry_msgs_msg_dds__Point_* p, double x, double y) {
  return (p->x_ - x) * (p->x_ - x) + (p->y_ - y) * (p->y_ - y);
}

static int skills_role(dds_entity_t pp) {
  dds_entity_t candidates_reader = reader(pp, &nuno_msgs_msg_dds__GraspCandidates__desc,
                                          "rt/" ROBOT "/perception/grasp_candidates", reliable_qos(1));
  dds_entity_t result_reader =
      reader(pp, &nuno_msgs_msg_dds__SkillResult__desc, "rt/" ROBOT "/skills/result", reliable_qos(10));
  dds_entity_t request_writer =
      writer(pp, &nuno_msgs_msg_dds__SkillRequest__desc, "rt/" ROBOT "/skills/request", reliable_qos(10));
  const uint64_t request_id = 4242;
  int candidates = 0, sent = 0, answered = 0, succeeded = 0;
  void* sample;
  for (const double t0 = now_s(); now_s() - t0 < 60 && !answered;) {
    if (!sent && take_one(candidates_reader, &sample)) {
      nuno_msgs_msg_dds__GraspCandidates_* c = sample;
      if (candidates++ == 0)
        printf("grasp_candidates: cloth %s, %u picks, %u drops, red share of the cloth %.2f, %u cloth pixels\n",
               c->cloth_found_ ? "found" : "not found", c->picks_._length, c->drops_._length, c->red_share_of_cloth_,
               c->cloth_pixels_);
      if (c->cloth_found_ && c->picks_._length > 0 && c->drops_._length > 0 && matched(request_writer)) {
        /* The pick nearest the middle of the arms' reach, dropped at the drop point nearest it. */
        uint32_t pick = 0, drop = 0;
        for (uint32_t k = 1; k < c->picks_._length; ++k)
          if (distance2(&c->picks_._buffer[k].position_, 0.40, 0.0) < distance2(&c->picks_._buffer[pick].position_, 0.40, 0.0))
            pick = k;
        const geometry_msgs_msg_dds__Point_ from = c->picks_._buffer[pick].position_;
        for (uint32_t k = 1; k < c->drops_._length; ++k)
          if (distance2(&c->drops_._buffer[k].position_, from.x_, from.y_) <
              distance2(&c->drops_._buffer[drop].position_, from.x_, from.y_))
            drop = k;
        nuno_msgs_msg_dds__SkillRequest_ r;
        memset(&r, 0, sizeof r);
        r.header_.frame_id_ = "world";
        r.request_id_ = request_id;
        r.skill_ = 0; /* PICK_PLACE */
        r.arm_ = 0;   /* ARM_AUTO */
        r.pick_ = from;
        r.drop_ = c->drops_._buffer[drop].position_;
        dds_sleepfor(DDS_MSECS(300)); /* the skills service's reader sees the match too */
        dds_write(request_writer, &r);
        sent = 1;
        printf("sent SkillRequest %llu: PICK_PLACE pick %u (%.3f, %.3f) -> drop %u (%.3f, %.3f)\n",
               (unsigned long long)request_id, pick, r.pick_.x_, r.pick_.y_, drop, r.drop_.x_, r.drop_.y_);
      }
      dds_return_loan(candidates_reader, &sample, 1);
    }
    if (sent && take_one(result_reader, &sample)) {
      nuno_msgs_msg_dds__SkillResult_* r = sample;
      if (r->request_id_ == request_id) {
        answered = 1;
        succeeded = r->success_;
        printf("SkillResult %llu: %s%s%s, arm %u, %u actions, planning %.3f s, execution %.2f s\n",
               (unsigned long long)r->request_id_, r->success_ ? "success" : "failure", r->success_ ? "" : ": ",
               r->reason_, r->arm_, r->actions_done_, r->planning_s_, r->execution_s_);
      }
      dds_return_loan(result_reader, &sample, 1);
    }
    dds_sleepfor(DDS_MSECS(1));
  }
  if (!answered) printf("no SkillResult for request %llu (%d candidates seen, sent: %d)\n", (unsigned long long)request_id,
                        candidates, sent);
  return answered && succeeded;
}

enum { kWidth = 640, kHeight = 480 };

/* A 640x480 rgb8 head-camera image of `pixels` (kWidth * kHeight * 3 bytes, not copied). */
static sensor_msgs_msg_dds__Image_ head_camera_image(uint8_t* pixels) {
  sensor_msgs_msg_dds__Image_ image;
  memset(&image, 0, sizeof image);
  image.header_.frame_id_ = "head_camera_optical_frame";
  image.width_ = kWidth;
  image.height_ = kHeight;
  image.encoding_ = "rgb8";
  image.step_ = kWidth * 3;
  image.data_._length = image.data_._maximum = kWidth * kHeight * 3;
  image.data_._buffer = pixels;
  return image;
}

static int camera_role(dds_entity_t pp) {
  dds_entity_t info_writer =
      writer(pp, &sensor_msgs_msg_dds__CameraInfo__desc, "rt/" ROBOT "/head_camera/camera_info", latched_qos());
  dds_entity_t pose_writer =
      writer(pp, &geometry_msgs_msg_dds__PoseStamped__desc, "rt/" ROBOT "/head_camera/pose", sensor_data_qos());
  dds_entity_t image_writer =
      writer(pp, &sensor_msgs_msg_dds__Image__desc, "rt/" ROBOT "/head_camera/image_raw", sensor_data_qos());
  dds_entity_t candidates_reader = reader(pp, &nuno_msgs_msg_dds__GraspCandidates__desc,
                                          "rt/" ROBOT "/perception/grasp_candidates", reliable_qos(1));

  /* A 60-degree pinhole camera 0.8 m above the table top (z = 0.8), looking straight down
     over x = 0.45: image right is the robot's right (-y), image down is towards it (-x). */
  const double f = 0.5 * kWidth / tan(0.5 * 1.0472), cx = 0.5 * (kWidth - 1), cy = 0.5 * (kHeight - 1);
  sensor_msgs_msg_dds__CameraInfo_ info;
  memset(&info, 0, sizeof info);
  info.header_.frame_id_ = "head_camera_optical_frame";
  info.width_ = kWidth;
  info.height_ = kHeight;
  info.distortion_model_ = "plumb_bob";
  double d[5] = {0, 0, 0, 0, 0};
  info.d_._length = info.d_._maximum = 5;
  info.d_._buffer = d;
  const double k[9] = {f, 0, cx, 0, f, cy, 0, 0, 1}, r[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1},
               p[12] = {f, 0, cx, 0, 0, f, cy, 0, 0, 0, 1, 0};
  memcpy(info.k_, k, sizeof k);
  memcpy(info.r_, r, sizeof r);
  memcpy(info.p_, p, sizeof p);
  info.binning_x_ = info.binning_y_ = 1;

  geometry_msgs_msg_dds__PoseStamped_ pose;
  memset(&pose, 0, sizeof pose);
  pose.header_.frame_id_ = "world";
  pose.pose_.position_.x_ = 0.45;
  pose.pose_.position_.z_ = 1.6;
  /* optical x = world -y, optical y = world -x, optical z = world -z */
  pose.pose_.orientation_.x_ = sqrt(0.5);
  pose.pose_.orientation_.y_ = -sqrt(0.5);

  /* The table (grey-blue) with a red cloth, 150 x 150 pixels, in the middle. */
  static uint8_t pixels[kWidth * kHeight * 3];
  for (int v = 0; v < kHeight; ++v)
    for (int u = 0; u < kWidth; ++u) {
      uint8_t* px = &pixels[(v * kWidth + u) * 3];
      const int cloth = abs(u - kWidth / 2) < 75 && abs(v - kHeight / 2) < 75;
      px[0] = cloth ? 200 : 115;
      px[1] = cloth ? 30 : 133;
      px[2] = cloth ? 35 : 148;
    }
  sensor_msgs_msg_dds__Image_ image = head_camera_image(pixels);

  int images = 0, info_sent = 0, candidates = 0, found = 0;
  double next_image = 0;
  void* sample;
  for (const double t0 = now_s(); now_s() - t0 < 30 && !found;) {
    if (!info_sent && matched(info_writer)) {
      dds_write(info_writer, &info);
      info_sent = 1;
      printf("camera_info sent: %dx%d fx %.1f\n", kWidth, kHeight, f);
    }
    if (info_sent && matched(image_writer) && now_s() >= next_image) {
      /* 5 Hz, each image with its pose, stamped alike (1 s apart in robot time). */
      next_image = now_s() + 0.2;
      ++images;
      image.header_.stamp_.sec_ = pose.header_.stamp_.sec_ = images;
      dds_write(pose_writer, &pose);
      dds_write(image_writer, &image);
    }
    if (take_one(candidates_reader, &sample)) {
      nuno_msgs_msg_dds__GraspCandidates_* c = sample;
      ++candidates;
      if (c->cloth_found_) {
        found = 1;
        printf("grasp_candidates for the image stamped %d s: cloth found, %u picks, %u drops, red share of the cloth %.2f, "
               "%u cloth pixels, square %.0f px\n",
               c->header_.stamp_.sec_, c->picks_._length, c->drops_._length, c->red_share_of_cloth_, c->cloth_pixels_,
               c->square_side_px_);
      }
      dds_return_loan(candidates_reader, &sample, 1);
    }
    dds_sleepfor(DDS_MSECS(2));
  }
  printf("sent %d images; received %d grasp_candidates\n", images, candidates);
  return found;
}

static int images_role(dds_entity_t pp, double rate_hz, double seconds) {
  dds_entity_t image_writer =
      writer(pp, &sensor_msgs_msg_dds__Image__desc, "rt/" ROBOT "/head_camera/image_raw", sensor_data_qos());
  static uint8_t pixels[kWidth * kHeight * 3];
  for (size_t k = 0; k < sizeof pixels; ++k) pixels[k] = (uint8_t)(k * 7);
  sensor_msgs_msg_dds__Image_ image = head_camera_image(pixels);
  for (const double t0 = now_s(); !matched(image_writer) && now_s() - t0 < 10;) dds_sleepfor(DDS_MSECS(10));
  dds_sleepfor(DDS_MSECS(500));
  int sent = 0;
  const double t0 = now_s();
  while (now_s() - t0 < seconds) {
    image.header_.stamp_.sec_ = sent;
    dds_write(image_writer, &image);
    ++sent;
    const double due = t0 + sent / rate_hz;
    while (now_s() < due) dds_sleepfor(DDS_USECS(200));
  }
  printf("sent %d images of %u bytes in %.1f s (%.1f Hz)\n", sent, image.data_._length, now_s() - t0, sent / (now_s() - t0));
  return 1;
}

static int listen_role(dds_entity_t pp, double seconds) {
  reader(pp, &sensor_msgs_msg_dds__JointState__desc, "rt/" ROBOT "/joint_states", sensor_data_qos());
  reader(pp, &sensor_msgs_msg_dds__JointState__desc, "rt/" ROBOT "/joint_states", reliable_qos(10));
  printf("listening on rt/" ROBOT "/joint_states for %.0f s: one best-effort and one RELIABLE subscription\n", seconds);
  fflush(stdout);
  dds_sleepfor(DDS_SECS(1) * seconds);
  return 1;
}

int main(int argc, char** argv) {
  const int known = argc >= 3 && (strcmp(argv[1], "hal") == 0 || strcmp(argv[1], "skills") == 0 ||
                                  strcmp(argv[1], "camera") == 0 || (strcmp(argv[1], "listen") == 0 && argc >= 4) ||
                                  (strcmp(argv[1], "images") == 0 && argc >= 5));
  if (!known) {
    fprintf(stderr, "usage: %s hal|skills|camera DOMAIN, %s listen DOMAIN SECONDS, %s images DOMAIN RATE SECONDS\n",
            argv[0], argv[0], argv[0]);
    return 2;
  }
  dds_qos_t* named = dds_create_qos();
  dds_qset_entity_name(named, "nuno_cyclone_peer");  /* the participant's name, as ROS 2 nodes announce theirs */
  const dds_entity_t pp = dds_create_participant((dds_domainid_t)atoi(argv[2]), named, NULL);
  dds_delete_qos(named);
  if (pp < 0) {
    fprintf(stderr, "dds_create_participant: %s\n", dds_strretcode(pp));
    return 2;
  }
  int ok = 0;
  if (strcmp(argv[1], "hal") == 0) ok = hal_role(pp);
  else if (strcmp(argv[1], "skills") == 0) ok = skills_role(pp);
  else if (strcmp(argv[1], "camera") == 0) ok = camera_role(pp);
  else if (strcmp(argv[1], "images") == 0) ok = images_role(pp, atof(argv[3]), atof(argv[4]));
  else ok = listen_role(pp, atof(argv[3]));
  dds_delete(pp);
  return ok ? 0 : 1;
}
