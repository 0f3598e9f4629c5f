// Loads the robot model: urdfdom for the kinematic tree, tinyxml2 for nuno's extension
// elements (<group>, <gripper>, <camera>), which urdfdom ignores.

#include "nuno/hal/robot_model.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <unordered_set>

#include <tinyxml2.h>
#include <urdf_model/model.h>
#include <urdf_parser/urdf_parser.h>

#include "nuno/hal/text.hpp"

namespace nuno::hal {
namespace {

using text::join;

// Builds error messages of the form "<source>: <what> (line N); <fix>".
class ErrorContext {
 public:
  explicit ErrorContext(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void fail(const std::string& what, const tinyxml2::XMLElement* at = nullptr) const {
    std::string message = source_ + ": " + what;
    if (at != nullptr) message += " (line " + std::to_string(at->GetLineNum()) + ")";
    throw ModelError(message);
  }

  const std::string& source() const { return source_; }

 private:
  std::string source_;
};

const char* required_attribute(const ErrorContext& ctx, const tinyxml2::XMLElement* element,
                               const char* attribute) {
  const char* value = element->Attribute(attribute);
  if (value == nullptr || *value == '\0') {
    ctx.fail(std::string("<") + element->Name() + "> has no " + attribute + "=\"...\" attribute; add it",
             element);
  }
  return value;
}

// A finite number, the whole attribute and nothing else ("0.5 " and "1e999" are refused).
double number_attribute(const ErrorContext& ctx, const tinyxml2::XMLElement* element,
                        const char* attribute, std::optional<double> fallback = std::nullopt) {
  const char* text = element->Attribute(attribute);
  if (text == nullptr) {
    if (fallback) return *fallback;
    ctx.fail(std::string("<") + element->Name() + "> has no " + attribute + "=\"...\" attribute; add it",
             element);
  }
  errno = 0;
  char* end = nullptr;
  const double value = std::strtod(text, &end);
  if (end == text || *end != '\0' || errno == ERANGE || !std::isfinite(value)) {
    ctx.fail(std::string("<") + element->Name() + "> " + attribute + "=\"" + text +
                 "\" is not a finite number; write a plain decimal number",
             element);
  }
  return value;
}

int positive_int_attribute(const ErrorContext& ctx, const tinyxml2::XMLElement* element,
                           const char* attribute) {
  const double value = number_attribute(ctx, element, attribute);
  if (value < 1 || value > 100000 || std::floor(value) != value) {
    ctx.fail(std::string("<") + element->Name() + "> " + attribute + "=\"" +
                 element->Attribute(attribute) + "\" must be a whole number of pixels between 1 and 100000",
             element);
  }
  return static_cast<int>(value);
}

const char* joint_type_name(int type) {
  switch (type) {
    case urdf::Joint::REVOLUTE: return "revolute";
    case urdf::Joint::CONTINUOUS: return "continuous";
    case urdf::Joint::PRISMATIC: return "prismatic";
    case urdf::Joint::FLOATING: return "floating";
    case urdf::Joint::PLANAR: return "planar";
    case urdf::Joint::FIXED: return "fixed";
    default: return "unknown";
  }
}

}  // namespace

std::shared_ptr<const RobotModel> RobotModel::from_urdf_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw ModelError(path.string() + ": cannot open the robot description (" + std::strerror(errno) +
                     "); check the path (the default is deploy/urdf/nextage.urdf)");
  }
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw ModelError(path.string() + ": cannot read the robot description");
  return from_urdf_string(text.str(), path.string());
}

std::shared_ptr<const RobotModel> RobotModel::from_urdf_string(const std::string& urdf_xml,
                                                               const std::string& source) {
  const ErrorContext ctx(source.empty() ? std::string("<urdf string>") : source);

  // tinyxml2 first: it names the line of a malformed document, urdfdom does not.
  tinyxml2::XMLDocument doc;
  if (doc.Parse(urdf_xml.c_str(), urdf_xml.size()) != tinyxml2::XML_SUCCESS) {
    ctx.fail(std::string("malformed XML: ") + doc.ErrorStr() + "; fix the XML syntax");
  }
  const tinyxml2::XMLElement* robot = doc.RootElement();
  if (robot == nullptr || std::strcmp(robot->Name(), "robot") != 0) {
    ctx.fail("the root element is not <robot>; this is not a URDF");
  }

  std::shared_ptr<urdf::ModelInterface> urdf = urdf::parseURDF(urdf_xml);
  if (!urdf) {
    ctx.fail("urdfdom refused the URDF (its console message above names the element); "
             "check every <link>/<joint>: names, parent/child links, <limit> on revolute and "
             "prismatic joints, a single root link");
  }

  std::shared_ptr<RobotModel> model(new RobotModel());
  model->name_ = urdf->getName();
  model->urdf_xml_ = urdf_xml;
  model->urdf_ = urdf;

  // --- groups: the controlled joints, in group order -----------------------------------
  std::unordered_set<std::string> group_names;
  for (const auto* g = robot->FirstChildElement("group"); g != nullptr; g = g->NextSiblingElement("group")) {
    JointGroup group;
    group.name = required_attribute(ctx, g, "name");
    if (!group_names.insert(group.name).second) {
      ctx.fail("group '" + group.name + "' is defined twice; give each <group> its own name", g);
    }
    for (const auto* j = g->FirstChildElement("joint"); j != nullptr; j = j->NextSiblingElement("joint")) {
      const std::string joint_name = required_attribute(ctx, j, "name");
      const auto urdf_joint = urdf->getJoint(joint_name);
      if (!urdf_joint) {
        ctx.fail("group '" + group.name + "' names joint '" + joint_name +
                     "', which the URDF does not have; use the name of a <joint> element",
                 j);
      }
      if (urdf_joint->type != urdf::Joint::REVOLUTE) {
        ctx.fail("group '" + group.name + "' joint '" + joint_name + "' is " +
                     joint_type_name(urdf_joint->type) + "; group joints must be revolute with <limit>",
                 j);
      }
      const auto& limits = urdf_joint->limits;
      if (!limits || !(limits->lower < limits->upper) || !(limits->velocity > 0)) {
        ctx.fail("group '" + group.name + "' joint '" + joint_name +
                     "' has no usable <limit>; give it lower < upper and velocity > 0",
                 j);
      }
      if (model->joint_index(joint_name)) {
        for (const auto& other : model->groups_) {
          for (const auto& n : other.joint_names) {
            if (n == joint_name) {
              ctx.fail("joint '" + joint_name + "' is in group '" + other.name + "' and again in group '" +
                           group.name + "'; a joint belongs to one group only",
                       j);
            }
          }
        }
        ctx.fail("joint '" + joint_name + "' is listed twice in group '" + group.name + "'; list it once", j);
      }
      Joint joint;
      joint.name = joint_name;
      joint.limits.lower_rad = limits->lower;
      joint.limits.upper_rad = limits->upper;
      joint.limits.velocity_rad_s = limits->velocity;
      joint.limits.effort_nm = limits->effort;
      joint.initial_position_rad = number_attribute(ctx, j, "initial", 0.0);
      if (joint.initial_position_rad < limits->lower || joint.initial_position_rad > limits->upper) {
        ctx.fail("joint '" + joint_name + "' initial=\"" + std::to_string(joint.initial_position_rad) +
                     "\" is outside its limits [" + std::to_string(limits->lower) + ", " +
                     std::to_string(limits->upper) + "]; choose an initial position within them",
                 j);
      }
      group.joint_names.push_back(joint_name);
      group.joint_indices.push_back(model->joints_.size());
      model->joints_.push_back(std::move(joint));
    }
    if (group.joint_names.empty()) {
      ctx.fail("group '" + group.name + "' has no <joint name=\"...\"/> children; list its joints", g);
    }
    model->groups_.push_back(std::move(group));
  }
  if (model->groups_.empty()) {
    ctx.fail("no <group> elements; add e.g. <group name=\"larm\"><joint name=\"LARM_JOINT0\" "
             "initial=\"0\"/>...</group> inside <robot> to say which joints are controlled");
  }

  // --- grippers ------------------------------------------------------------------------
  for (const auto* g = robot->FirstChildElement("gripper"); g != nullptr;
       g = g->NextSiblingElement("gripper")) {
    Gripper gripper;
    gripper.hand = required_attribute(ctx, g, "hand");
    gripper.group = required_attribute(ctx, g, "group");
    gripper.link = required_attribute(ctx, g, "link");
    if (model->gripper(gripper.hand) != nullptr) {
      ctx.fail("gripper hand '" + gripper.hand + "' is defined twice; give each <gripper> its own hand", g);
    }
    if (model->group(gripper.group) == nullptr) {
      std::vector<std::string> names;
      for (const auto& group : model->groups_) names.push_back(group.name);
      ctx.fail("gripper '" + gripper.hand + "' hangs from group '" + gripper.group +
                   "', which is not defined; use one of: " + join(names),
               g);
    }
    if (!urdf->getLink(gripper.link)) {
      ctx.fail("gripper '" + gripper.hand + "' link '" + gripper.link +
                   "' is not a link of the URDF; name a <link> element",
               g);
    }
    gripper.open_width_m = number_attribute(ctx, g, "open_width");
    gripper.closed_width_m = number_attribute(ctx, g, "closed_width");
    gripper.motion_time_s = number_attribute(ctx, g, "motion_time");
    if (gripper.closed_width_m < 0 || gripper.open_width_m <= gripper.closed_width_m) {
      ctx.fail("gripper '" + gripper.hand + "' needs 0 <= closed_width < open_width (metres)", g);
    }
    if (gripper.motion_time_s <= 0) {
      ctx.fail("gripper '" + gripper.hand + "' motion_time must be > 0 seconds", g);
    }
    for (const auto* j = g->FirstChildElement("joint"); j != nullptr; j = j->NextSiblingElement("joint")) {
      const std::string joint_name = required_attribute(ctx, j, "name");
      const auto urdf_joint = urdf->getJoint(joint_name);
      if (!urdf_joint) {
        ctx.fail("gripper '" + gripper.hand + "' names finger joint '" + joint_name +
                     "', which the URDF does not have; use the name of a <joint> element",
                 j);
      }
      if (urdf_joint->type != urdf::Joint::PRISMATIC) {
        ctx.fail("gripper '" + gripper.hand + "' finger joint '" + joint_name + "' is " +
                     joint_type_name(urdf_joint->type) + "; finger joints must be prismatic",
                 j);
      }
      if (model->joint_index(joint_name)) {
        ctx.fail("finger joint '" + joint_name + "' is also in a group; fingers are not group joints", j);
      }
      for (const auto& other : model->grippers_) {
        if (std::find(other.finger_joints.begin(), other.finger_joints.end(), joint_name) != other.finger_joints.end())
          ctx.fail("finger joint '" + joint_name + "' is already a finger of gripper '" + other.hand +
                       "'; each finger joint belongs to one gripper",
                   j);
      }
      if (std::find(gripper.finger_joints.begin(), gripper.finger_joints.end(), joint_name) != gripper.finger_joints.end())
        ctx.fail("gripper '" + gripper.hand + "' lists finger joint '" + joint_name + "' twice; name it once", j);
      gripper.finger_joints.push_back(joint_name);
    }
    if (gripper.finger_joints.empty()) {
      ctx.fail("gripper '" + gripper.hand + "' has no <joint name=\"...\"/> finger joints; list them", g);
    }
    model->grippers_.push_back(std::move(gripper));
  }

  // --- cameras -------------------------------------------------------------------------
  for (const auto* c = robot->FirstChildElement("camera"); c != nullptr; c = c->NextSiblingElement("camera")) {
    CameraSpec camera;
    camera.name = required_attribute(ctx, c, "name");
    camera.optical_frame = required_attribute(ctx, c, "frame");
    if (model->camera(camera.name) != nullptr) {
      ctx.fail("camera '" + camera.name + "' is defined twice; give each <camera> its own name", c);
    }
    if (!urdf->getLink(camera.optical_frame)) {
      ctx.fail("camera '" + camera.name + "' frame '" + camera.optical_frame +
                   "' is not a link of the URDF; name the camera's optical frame <link>",
               c);
    }
    camera.width_px = positive_int_attribute(ctx, c, "width");
    camera.height_px = positive_int_attribute(ctx, c, "height");
    camera.horizontal_fov_rad = number_attribute(ctx, c, "horizontal_fov");
    if (!(camera.horizontal_fov_rad > 0 && camera.horizontal_fov_rad < M_PI)) {
      ctx.fail("camera '" + camera.name + "' horizontal_fov must be between 0 and pi radians", c);
    }
    model->cameras_.push_back(std::move(camera));
  }
  return model;
}

std::optional<std::size_t> RobotModel::joint_index(std::string_view joint_name) const {
  for (std::size_t i = 0; i < joints_.size(); ++i) {
    if (joints_[i].name == joint_name) return i;
  }
  return std::nullopt;
}

std::vector<double> RobotModel::initial_positions_rad() const {
  std::vector<double> out;
  out.reserve(joints_.size());
  for (const auto& j : joints_) out.push_back(j.initial_position_rad);
  return out;
}

const JointGroup* RobotModel::group(std::string_view group_name) const {
  for (const auto& g : groups_) {
    if (g.name == group_name) return &g;
  }
  return nullptr;
}

const Gripper* RobotModel::gripper(std::string_view hand) const {
  for (const auto& g : grippers_) {
    if (g.hand == hand) return &g;
  }
  return nullptr;
}

const CameraSpec* RobotModel::camera(std::string_view camera_name) const {
  for (const auto& c : cameras_) {
    if (c.name == camera_name) return &c;
  }
  return nullptr;
}

}  // namespace nuno::hal
