#include "dynamics/math/urdf.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <console_bridge/console.h>
#include <tinyxml.h>
#include <urdf_parser/urdf_parser.h>

namespace sotvsa::dynamics {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kInertiaRelTol = 1e-6;
constexpr double kPlaceholderMass = 1e-4;  // kg: below it, a non-PSD inertia is dropped

// Collects urdfdom's console_bridge messages instead of printing them, so that its
// complaints end up in our exception text.
class MessageCollector : public console_bridge::OutputHandler {
public:
  MessageCollector() { console_bridge::useOutputHandler(this); }
  ~MessageCollector() override { console_bridge::restorePreviousOutputHandler(); }
  MessageCollector(const MessageCollector&) = delete;
  MessageCollector& operator=(const MessageCollector&) = delete;
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_WARN) {
      if (!text_.empty()) text_ += "; ";
      text_ += text;
    }
  }
  const std::string& text() const { return text_; }

private:
  std::string text_;
};

[[noreturn]] void fail(const std::string& source, const std::string& what) {
  throw UrdfError("URDF " + source + ": " + what);
}

std::string quoted(const std::string& s) { return "'" + s + "'"; }

struct XmlJoint {
  std::string name, type, parent, child;
};

// The tree structure, read straight from the XML in file order, checked before urdfdom
// sees it (urdfdom's own errors for these cases are terse or, for a loop below a valid
// root, missing).
struct Structure {
  std::vector<std::string> links;
  std::vector<XmlJoint> joints;
  std::string root;
  std::map<std::string, std::vector<int>> children;  // link -> joint indices, sibling order
  // Rotor inertias from <transmission> elements (Drake's extension), joint -> armature.
  std::vector<std::pair<std::string, double>> rotors;
};

// A finite number >= 0 in <element value="...">, or `fallback` if the element is absent.
double nonnegative_value(const TiXmlElement* parent, const char* element, double fallback, const std::string& where,
                         const std::string& source) {
  const TiXmlElement* e = parent->FirstChildElement(element);
  if (!e) return fallback;
  const char* text = e->Attribute("value");
  char* end = nullptr;
  const double v = text ? std::strtod(text, &end) : 0.0;
  if (!text || end == text || !std::isfinite(v) || v < 0.0)
    fail(source, where + ": <" + element + " value=\"" + (text ? text : "") + "\"> is not a finite number >= 0");
  return v;
}

// <transmission><joint name="j"/><actuator><drake:rotor_inertia value="Ir"/>
// <drake:gear_ratio value="n"/></actuator></transmission> gives joint j the armature
// Ir n^2 (Drake's reflected inertia; n defaults to 1). Transmissions without a rotor
// inertia (ROS control's) are ignored.
void read_rotors(const TiXmlElement& robot, Structure& s, const std::string& source) {
  std::set<std::string> movable;
  for (const XmlJoint& j : s.joints)
    if (j.type == "revolute" || j.type == "continuous" || j.type == "prismatic") movable.insert(j.name);
  std::set<std::string> driven;
  for (const TiXmlElement* t = robot.FirstChildElement("transmission"); t; t = t->NextSiblingElement("transmission")) {
    const char* tn = t->Attribute("name");
    const std::string where = "transmission " + quoted(tn ? tn : "");
    const TiXmlElement* actuator = t->FirstChildElement("actuator");
    if (!actuator || !actuator->FirstChildElement("drake:rotor_inertia")) continue;
    const TiXmlElement* joint = t->FirstChildElement("joint");
    const char* jn = joint ? joint->Attribute("name") : nullptr;
    if (!jn) fail(source, where + " has a rotor inertia but no <joint name=...>");
    if (!movable.count(jn))
      fail(source, where + " drives joint " + quoted(jn) + ", which is not a revolute, continuous or prismatic joint of the file");
    if (!driven.insert(jn).second) fail(source, "joint " + quoted(jn) + " has the rotor inertias of two transmissions");
    const double inertia = nonnegative_value(actuator, "drake:rotor_inertia", 0.0, where, source);
    const double ratio = nonnegative_value(actuator, "drake:gear_ratio", 1.0, where, source);
    s.rotors.emplace_back(jn, inertia * ratio * ratio);
  }
}

// urdfdom turns a mass or inertia it cannot parse ("nan", "inf", "1e400") into no
// inertia at all, silently; so the numbers of <inertial> are read here first.
void check_inertial_numbers(const TiXmlElement& link, const char* name, const std::string& source) {
  const TiXmlElement* inertial = link.FirstChildElement("inertial");
  if (!inertial) return;
  auto check = [&](const TiXmlElement* e, const char* element, const char* attribute) {
    if (!e) return;
    const char* text = e->Attribute(attribute);
    if (!text) return;  // a missing attribute is urdfdom's to report
    char* end = nullptr;
    const double v = std::strtod(text, &end);
    if (end == text || !std::isfinite(v))
      fail(source, "link '" + std::string(name) + "': <" + element + " " + attribute + "=\"" + text +
                       "\"> is not a finite number");
  };
  check(inertial->FirstChildElement("mass"), "mass", "value");
  const TiXmlElement* inertia = inertial->FirstChildElement("inertia");
  for (const char* a : {"ixx", "ixy", "ixz", "iyy", "iyz", "izz"}) check(inertia, "inertia", a);
}

Structure read_structure(const std::string& xml, const std::string& source, SiblingOrder order) {
  TiXmlDocument doc;
  doc.Parse(xml.c_str());
  if (doc.Error())
    fail(source, std::string("is not valid XML (") + doc.ErrorDesc() + " at line " +
                     std::to_string(doc.ErrorRow()) + ")");
  const TiXmlElement* robot = doc.RootElement();
  if (!robot) fail(source, "is empty");
  if (std::string(robot->Value()) != "robot")
    fail(source, "is not a URDF: its root element is <" + std::string(robot->Value()) +
                     ">, not <robot>");
  Structure s;
  std::set<std::string> link_names;
  for (const TiXmlElement* l = robot->FirstChildElement("link"); l;
       l = l->NextSiblingElement("link")) {
    const char* n = l->Attribute("name");
    if (!n) fail(source, "a <link> has no name");
    if (!link_names.insert(n).second) fail(source, "uses the link name '" + std::string(n) + "' twice");
    // Every frame is a link's or the world's: with the names unique and not the world's,
    // no two frames share a name.
    if (std::string(n) == kWorldName)
      fail(source, "link name '" + std::string(n) + "' is used twice: it is the world frame's; rename the link");
    check_inertial_numbers(*l, n, source);
    s.links.emplace_back(n);
  }
  if (s.links.empty()) fail(source, "has no <link>: there is no root link");
  std::map<std::string, int> parent_joint;
  auto known = [&](const std::string& l) { return link_names.count(l) > 0; };
  for (const TiXmlElement* j = robot->FirstChildElement("joint"); j;
       j = j->NextSiblingElement("joint")) {
    XmlJoint xj;
    const char* n = j->Attribute("name");
    const char* t = j->Attribute("type");
    const TiXmlElement* p = j->FirstChildElement("parent");
    const TiXmlElement* c = j->FirstChildElement("child");
    xj.name = n ? n : "";
    xj.type = t ? t : "";
    if (!p || !p->Attribute("link") || !c || !c->Attribute("link"))
      fail(source, "joint " + quoted(xj.name) + " lacks a <parent link> or <child link>");
    xj.parent = p->Attribute("link");
    xj.child = c->Attribute("link");
    if (!known(xj.parent))
      fail(source, "joint " + quoted(xj.name) + " names parent link " + quoted(xj.parent) +
                       ", which is not defined");
    if (!known(xj.child))
      fail(source, "joint " + quoted(xj.name) + " names child link " + quoted(xj.child) +
                       ", which is not defined");
    const int idx = static_cast<int>(s.joints.size());
    if (auto it = parent_joint.find(xj.child); it != parent_joint.end())
      fail(source, "link " + quoted(xj.child) + " is the child of two joints, " +
                       quoted(s.joints[it->second].name) + " and " + quoted(xj.name) +
                       ": the joints form a loop, and a URDF must be a tree");
    parent_joint[xj.child] = idx;
    s.children[xj.parent].push_back(idx);
    s.joints.push_back(xj);
  }
  std::vector<std::string> roots;
  for (const auto& l : s.links)
    if (!parent_joint.count(l)) roots.push_back(l);
  if (roots.empty())
    fail(source, "has no root link: every link is the child of a joint, so the joints "
                 "form a loop (for instance through link " + quoted(s.links.front()) + ")");
  if (roots.size() > 1) {
    std::string names;
    for (const auto& r : roots) names += (names.empty() ? "" : ", ") + quoted(r);
    fail(source, "has " + std::to_string(roots.size()) + " root links (" + names +
                     "): a URDF must be one tree");
  }
  read_rotors(*robot, s, source);
  s.root = roots.front();
  if (order == SiblingOrder::joint_name)
    for (auto& [link, joints] : s.children)
      std::stable_sort(joints.begin(), joints.end(),
                       [&](int a, int b) { return s.joints[a].name < s.joints[b].name; });
  // With one root and one parent per link, a link not reached from the root lies on a loop.
  // (An explicit stack: a recursive walk overflows on a long chain.)
  std::map<std::string, bool> reached;
  std::vector<std::string> to_reach{s.root};
  while (!to_reach.empty()) {
    const std::string l = std::move(to_reach.back());
    to_reach.pop_back();
    reached[l] = true;
    for (int j : s.children[l]) to_reach.push_back(s.joints[j].child);
  }
  for (const auto& l : s.links)
    if (!reached.count(l))
      fail(source, "link " + quoted(l) + " is not connected to the root link " +
                       quoted(s.root) + ": its joints form a loop");
  return s;
}

Transform to_transform(const urdf::Pose& pose) {
  const Eigen::Quaterniond r(pose.rotation.w, pose.rotation.x, pose.rotation.y,
                             pose.rotation.z);
  return {r.normalized().toRotationMatrix(),
          Vector3(pose.position.x, pose.position.y, pose.position.z)};
}

// The link's inertia in its own frame, checked (zero for a link without <inertial>). A
// link whose principal moments violate the triangle inequality is kept as given and noted
// in `nonphysical`; one of negligible mass whose inertia is not positive semi-definite is
// set to zero and noted in `dropped` (the caller warns or refuses, once for the file).
Inertia link_inertia(const urdf::Link& link, const std::string& source,
                     std::vector<NonPhysicalInertia>& nonphysical, std::vector<std::string>& dropped) {
  if (!link.inertial) return Inertia::zero();
  const urdf::Inertial& in = *link.inertial;
  const std::string where = "link " + quoted(link.name);
  if (!std::isfinite(in.mass)) fail(source, where + " has a non-finite mass");
  if (in.mass < 0.0) {
    std::ostringstream os;
    os << where << " has a negative mass (" << in.mass << " kg)";
    fail(source, os.str());
  }
  Matrix3 Ii;
  Ii << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
  if (!Ii.allFinite()) fail(source, where + " has a non-finite inertia");
  const Eigen::SelfAdjointEigenSolver<Matrix3> eig(Ii);
  const Vector3 pm = eig.eigenvalues();  // ascending
  const double tol = kInertiaRelTol * std::max(Ii.trace(), 0.0) + 1e-15;
  if (pm[0] < -tol) {
    if (in.mass < kPlaceholderMass) {
      dropped.push_back(link.name);
      return Inertia::zero();
    }
    std::ostringstream os;
    os << where << " has a rotational inertia that is not positive semi-definite (principal moments "
       << pm[0] << ", " << pm[1] << ", " << pm[2] << " kg m^2): the mass matrix would be indefinite";
    fail(source, os.str());
  }
  if (pm[0] + pm[1] < pm[2] - tol)
    nonphysical.push_back(NonPhysicalInertia{link.name, pm, (pm[2] - pm[0] - pm[1]) / pm[2]});
  const Transform X = to_transform(in.origin);
  // Inertia in the link frame: rotate the inertial frame's tensor, place its CoM.
  return Inertia::from_com(in.mass, X.p, X.R * Ii * X.R.transpose());
}

// "2 links have ...: 'a' (I1 + I2 = ... < I3 = ... kg m^2, short by 2.5 %), 'b' (...)".
std::string describe_nonphysical(const std::vector<NonPhysicalInertia>& links) {
  std::ostringstream os;
  os << links.size() << (links.size() == 1 ? " link has" : " links have")
     << " principal moments of inertia that violate the triangle inequality I1 + I2 >= I3 (no rigid "
        "body has them): ";
  for (std::size_t i = 0; i < links.size(); ++i) {
    const NonPhysicalInertia& l = links[i];
    std::ostringstream pct;
    pct.precision(l.shortfall < 0.1 ? 2 : 3);
    pct << 100.0 * l.shortfall;
    os << (i ? ", " : "") << quoted(l.link) << " (I1 + I2 = " << l.principal_moments[0] + l.principal_moments[1]
       << " < I3 = " << l.principal_moments[2] << " kg m^2, short by " << pct.str() << " % of I3)";
  }
  return os.str();
}

// A rotation taking z onto the unit axis a.
Matrix3 align_z_to(const Vector3& a) {
  if ((a - Vector3::UnitZ()).norm() < 1e-12) return Matrix3::Identity();
  if ((a + Vector3::UnitZ()).norm() < 1e-12) return Vector3(1, -1, -1).asDiagonal();
  return Eigen::Quaterniond::FromTwoVectors(Vector3::UnitZ(), a).toRotationMatrix();
}

class Builder {
public:
  Builder(const Structure& s, const urdf::ModelInterface& u, const std::string& source,
          Model& m)
      : s_(s), u_(u), source_(source), m_(m) {}

  void build(RootJoint root) {
    int body = 0;
    Transform link_in_body;
    if (root == RootJoint::free_flyer) {
      body = m_.add_body(0, JointType::free_flyer, Transform::identity(), Inertia::zero(),
                         s_.root, "root_joint", /*refresh=*/false);
    }
    // Depth first, children in the order of s_.children (file order, or by joint name),
    // with an explicit stack rather than recursion:
    // a long chain (a 20 000-joint URDF) overflowed the call stack. A joint's item, when
    // taken, pushes its child link's, which is taken next: a subtree is finished before
    // the next sibling joint, so bodies are numbered as a recursive walk numbers them.
    pending_.push_back(Item{-1, s_.root, body, link_in_body, root == RootJoint::free_flyer});
    while (!pending_.empty()) {
      const Item item = pending_.back();
      pending_.pop_back();
      if (item.joint < 0) {
        visit_link(item.link, item.body, item.placement, item.is_body_link);
      } else {
        visit_joint(item.joint, item.body, item.placement);
      }
    }
    m_.finalize();
  }

private:
  // What is left to walk: a link (joint < 0) to enter with its body and its placement in
  // that body, or a joint of the link placed at `placement` in `body`.
  struct Item {
    int joint;
    std::string link;
    int body;
    Transform placement;
    bool is_body_link;
  };

  void visit_link(const std::string& link_name, int body, const Transform& bMl, bool is_body_link) {
    const auto link = u_.getLink(link_name);
    if (!is_body_link) m_.frames.push_back(Frame{link_name, body, bMl});
    const Inertia I = link_inertia(*link, source_, m_.nonphysical_inertias, m_.dropped_inertias);
    if (body != 0) m_.bodies[body].inertia += I.transformed(bMl);
    const auto it = s_.children.find(link_name);
    if (it == s_.children.end()) return;
    // Reversed onto the stack, so that they are taken in s_.children's order.
    for (auto j = it->second.rbegin(); j != it->second.rend(); ++j) pending_.push_back(Item{*j, {}, body, bMl, false});
  }

  void visit_joint(int j, int body, const Transform& bMl) {
    const XmlJoint& xj = s_.joints[j];
    const auto joint = u_.getJoint(xj.name);
    const Transform origin = bMl * to_transform(joint->parent_to_joint_origin_transform);
    if (joint->type == urdf::Joint::FIXED) {
      pending_.push_back(Item{-1, xj.child, body, origin, false});
      return;
    }
    JointType type;
    switch (joint->type) {
      case urdf::Joint::REVOLUTE:
      case urdf::Joint::CONTINUOUS: type = JointType::revolute; break;
      case urdf::Joint::PRISMATIC: type = JointType::prismatic; break;
      default:
        fail(source_, "joint " + quoted(xj.name) + " has type " + quoted(xj.type) +
                          ", which is not supported (revolute, continuous, prismatic, "
                          "fixed)");
    }
    Vector3 axis(joint->axis.x, joint->axis.y, joint->axis.z);
    if (axis.norm() < 1e-9) fail(source_, "joint " + quoted(xj.name) + " has a zero axis");
    axis.normalize();
    const Matrix3 Ra = align_z_to(axis);
    const int child = m_.add_body(body, type, origin * Transform{Ra, Vector3::Zero()},
                                  Inertia::zero(), xj.child, xj.name, /*refresh=*/false);
    // The link frame seen from the (aligned) body frame.
    const Transform lMb_inv{Ra.transpose(), Vector3::Zero()};
    m_.frames.back().placement = lMb_inv;
    const Body& b = m_.bodies[child];
    if (joint->limits) {
      if (joint->type != urdf::Joint::CONTINUOUS) {
        if (joint->limits->lower > joint->limits->upper)
          fail(source_, "joint " + quoted(xj.name) + " has its lower limit " + std::to_string(joint->limits->lower) +
                            " above its upper limit " + std::to_string(joint->limits->upper) +
                            " (swap them in <limit lower=... upper=...>)");
        m_.lower_position[b.idx_q] = joint->limits->lower;
        m_.upper_position[b.idx_q] = joint->limits->upper;
      }
      if (joint->limits->velocity > 0) m_.velocity_limit[b.idx_v] = joint->limits->velocity;
      if (joint->limits->effort > 0) m_.effort_limit[b.idx_v] = joint->limits->effort;
    }
    pending_.push_back(Item{-1, xj.child, child, lMb_inv, true});
  }

  const Structure& s_;
  const urdf::ModelInterface& u_;
  const std::string& source_;
  Model& m_;
  std::vector<Item> pending_;
};

// urdfdom's parsed tree owns each link's children through shared pointers (child_links,
// child_joints, parent_joint), so its destructor recurses once per link of a chain: a few
// thousand links overflow a small thread stack (256 KiB under ASan). Cutting those links
// first, while the model's maps still hold every link and joint, leaves each one to be
// destroyed alone, on a stack of constant depth.
class ReleaseTreeIteratively {
public:
  explicit ReleaseTreeIteratively(urdf::ModelInterfaceSharedPtr& model) : model_(model) {}
  ~ReleaseTreeIteratively() {
    if (!model_) return;
    for (auto& named : model_->links_) {
      const urdf::LinkSharedPtr& link = named.second;
      if (!link) continue;
      link->child_links.clear();
      link->child_joints.clear();
      link->parent_joint.reset();
    }
  }
  ReleaseTreeIteratively(const ReleaseTreeIteratively&) = delete;
  ReleaseTreeIteratively& operator=(const ReleaseTreeIteratively&) = delete;

private:
  urdf::ModelInterfaceSharedPtr& model_;
};

}  // namespace

Model load_urdf_string(const std::string& xml, const UrdfOptions& options, const std::string& source) {
  const Structure s = read_structure(xml, source, options.sibling_order);
  urdf::ModelInterfaceSharedPtr u;
  const ReleaseTreeIteratively release(u);  // before u, on every way out
  {
    MessageCollector messages;
    u = urdf::parseURDF(xml);
    if (!u) fail(source, "urdfdom rejected it: " + messages.text());
  }
  Model m;
  m.name = u->getName();
  Builder(s, *u, source, m).build(options.root);
  for (const auto& [joint, armature] : s.rotors) m.set_armature(joint, armature);
  if (!m.nonphysical_inertias.empty()) {
    const std::string what = describe_nonphysical(m.nonphysical_inertias);
    if (options.strict_inertia)
      fail(source, what + "; refused because strict_inertia is set (unset it to load them as given, as Pinocchio "
                          "and urdfdom do)");
    m.load_warnings.push_back("URDF " + source + ": " + what +
                              "; loaded as given (the dynamics only need a positive semi-definite inertia; "
                              "strict_inertia refuses such files)");
  }
  if (!m.dropped_inertias.empty()) {
    std::string names;
    for (const std::string& l : m.dropped_inertias) names += (names.empty() ? "" : ", ") + quoted(l);
    const std::string what = std::to_string(m.dropped_inertias.size()) +
                             (m.dropped_inertias.size() == 1 ? " link" : " links") +
                             " of negligible mass (< 1e-4 kg) with a rotational inertia that is not positive "
                             "semi-definite: " + names;
    if (options.strict_inertia) fail(source, what + "; refused because strict_inertia is set");
    m.load_warnings.push_back("URDF " + source + ": " + what +
                              "; their inertias are set to zero (kept, they would make the mass matrix indefinite)");
  }
  for (const std::string& w : m.load_warnings) {
    if (options.warn) options.warn(w);
    else std::fprintf(stderr, "warning: %s\n", w.c_str());
  }
  return m;
}

Model load_urdf_string(const std::string& xml, RootJoint root, const std::string& source) {
  UrdfOptions options;
  options.root = root;
  return load_urdf_string(xml, options, source);
}

Model load_urdf(const std::string& path, const UrdfOptions& options) {
  std::ifstream in(path);
  if (!in) fail(quoted(path), "cannot be opened (missing file or no read permission)");
  std::stringstream buf;
  buf << in.rdbuf();
  return load_urdf_string(buf.str(), options, quoted(path));
}

Model load_urdf(const std::string& path, RootJoint root) {
  UrdfOptions options;
  options.root = root;
  return load_urdf(path, options);
}

Eigen::VectorXd load_urdf_posture(const std::string& path, const Model& model,
                                  const std::string& posture) {
  const std::string source = quoted(path);
  TiXmlDocument doc;
  if (!doc.LoadFile(path.c_str())) fail(source, "cannot be read as XML");
  const TiXmlElement* robot = doc.RootElement();
  if (!robot || std::string(robot->Value()) != "robot") fail(source, "is not a URDF");
  const TiXmlElement* found = nullptr;
  for (const TiXmlElement* p = robot->FirstChildElement("sotvsa_posture"); p;
       p = p->NextSiblingElement("sotvsa_posture"))
    if (p->Attribute("name") && posture == p->Attribute("name")) found = p;
  if (!found) fail(source, "has no <sotvsa_posture name=" + quoted(posture) + ">");
  Eigen::VectorXd q = Eigen::VectorXd::Zero(model.nq);
  for (int i = 1; i < model.nbodies(); ++i)
    if (model.bodies[i].type == JointType::free_flyer) {
      const int iq = model.bodies[i].idx_q;
      q[iq + 6] = 1.0;
      if (const char* xyz = found->Attribute("root_xyz")) {
        std::istringstream is(xyz);
        is >> q[iq] >> q[iq + 1] >> q[iq + 2];
        if (!is) fail(source, "posture " + quoted(posture) + ": bad root_xyz");
      }
    }
  for (const TiXmlElement* j = found->FirstChildElement("joint"); j;
       j = j->NextSiblingElement("joint")) {
    const char* name = j->Attribute("name");
    double value = 0.0;
    if (!name || j->QueryDoubleAttribute("value", &value) != TIXML_SUCCESS)
      fail(source, "posture " + quoted(posture) + ": a <joint> lacks a name or a value");
    int iq = -1;
    for (int i = 1; i < model.nbodies(); ++i)
      if (model.bodies[i].joint_name == name && model.bodies[i].nq == 1)
        iq = model.bodies[i].idx_q;
    if (iq < 0)
      fail(source, "posture " + quoted(posture) + " names joint " + quoted(name) +
                       ", which the model has not");
    if (value < model.lower_position[iq] || value > model.upper_position[iq])
      fail(source, "posture " + quoted(posture) + ": joint " + quoted(name) +
                       " is outside its limits");
    q[iq] = value;
  }
  return q;
}

}  // namespace sotvsa::dynamics
