#pragma once
// The message types the fuzzers feed, in one list: an input's first byte picks one (modulo the
// count), the rest is its CDR payload with the 4-byte encapsulation header, as on the wire.

#include "diagnostic_msgs/msg/DiagnosticArrayPubSubTypes.h"
#include "geometry_msgs/msg/PoseStampedPubSubTypes.h"
#include "nuno_msgs/msg/ClothStatePubSubTypes.h"
#include "nuno_msgs/msg/FoldLinesPubSubTypes.h"
#include "nuno_msgs/msg/GraspCandidatesPubSubTypes.h"
#include "nuno_msgs/msg/GripperCommandPubSubTypes.h"
#include "nuno_msgs/msg/GripperStatePubSubTypes.h"
#include "nuno_msgs/msg/HalCommandPubSubTypes.h"
#include "nuno_msgs/msg/HalStatePubSubTypes.h"
#include "nuno_msgs/msg/LearnerStatusPubSubTypes.h"
#include "nuno_msgs/msg/SimControlPubSubTypes.h"
#include "nuno_msgs/msg/SkillRequestPubSubTypes.h"
#include "nuno_msgs/msg/SkillResultPubSubTypes.h"
#include "nuno_msgs/msg/TrajectoryStatusPubSubTypes.h"
#include "rosgraph_msgs/msg/ClockPubSubTypes.h"
#include "sensor_msgs/msg/CameraInfoPubSubTypes.h"
#include "sensor_msgs/msg/ImagePubSubTypes.h"
#include "sensor_msgs/msg/JointStatePubSubTypes.h"
#include "std_msgs/msg/BoolPubSubTypes.h"
#include "std_msgs/msg/StringPubSubTypes.h"
#include "trajectory_msgs/msg/JointTrajectoryPubSubTypes.h"

// X(index, namespace, Type): the index is the input's first byte.
#define NUNO_FUZZ_MESSAGE_TYPES(X)          \
  X(0, sensor_msgs::msg, Image)             \
  X(1, sensor_msgs::msg, CameraInfo)        \
  X(2, sensor_msgs::msg, JointState)        \
  X(3, trajectory_msgs::msg, JointTrajectory) \
  X(4, std_msgs::msg, String)               \
  X(5, rosgraph_msgs::msg, Clock)           \
  X(6, geometry_msgs::msg, PoseStamped)     \
  X(7, nuno_msgs::msg, GripperCommand)      \
  X(8, nuno_msgs::msg, GripperState)        \
  X(9, nuno_msgs::msg, HalCommand)          \
  X(10, nuno_msgs::msg, HalState)           \
  X(11, nuno_msgs::msg, SimControl)         \
  X(12, nuno_msgs::msg, ClothState)         \
  X(13, nuno_msgs::msg, GraspCandidates)    \
  X(14, nuno_msgs::msg, SkillRequest)       \
  X(15, nuno_msgs::msg, SkillResult)        \
  X(16, nuno_msgs::msg, TrajectoryStatus)   \
  X(17, nuno_msgs::msg, LearnerStatus)     \
  X(18, std_msgs::msg, Bool)               \
  X(19, nuno_msgs::msg, FoldLines)         \
  X(20, diagnostic_msgs::msg, DiagnosticArray)

inline constexpr unsigned kFuzzMessageTypeCount = 21;
