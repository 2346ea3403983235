#include "quadtrack/physics/simulation.hpp"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <optional>
#include <stdexcept>

#include "quadtrack/common/format.hpp"
#include "quadtrack/common/param_error.hpp"
#include "quadtrack/io/config.hpp"

namespace quadtrack::physics {
namespace {

constexpr const char* kModelName = "quadtrack.xml";

// The indices of one leg in the model.
struct LegIds {
  int qpos[3], dof[3], act[3];
  int foot_geom;
};

int requireId(const mjModel* m, int type, const std::string& name) {
  const int id = mj_name2id(m, type, name.c_str());
  if (id < 0) throw std::runtime_error("MuJoCo model has no '" + name + "'");
  return id;
}

// MuJoCo prints its warnings on stdout (37 000 lines of "Nan, Inf or huge
// value in QACC" in 10 s for a diverging model) and its errors too, then
// exits: stdout is the commands' report, so both go to stderr, warnings a few
// times only (the step loop refuses a diverging simulation itself).
constexpr int kWarningsShown = 5;

// MuJoCo's words for a diverging step: the step loop reports it as one error.
constexpr const char* kBadQaccWarning = "Nan, Inf or huge value in QACC";

void warningToStderr(const char* message) {
  if (std::strncmp(message, kBadQaccWarning, std::strlen(kBadQaccWarning)) == 0) return;
  static std::atomic<int> shown{0};
  const int n = shown.fetch_add(1);
  if (n < kWarningsShown) std::fprintf(stderr, "quadtrack: MuJoCo warning: %s\n", message);
  else if (n == kWarningsShown) std::fprintf(stderr, "quadtrack: (further MuJoCo warnings not shown)\n");
}

[[noreturn]] void errorToStderr(const char* message) {
  // MuJoCo's error handler must not return, and an exception may not cross its C frames.
  std::fprintf(stderr, "quadtrack: error: MuJoCo: %s\n", message);
  std::fflush(stderr);
  std::_Exit(1);
}

}  // namespace

void routeMujocoMessages() {
  static const bool routed = [] {
    mju_user_warning = &warningToStderr;
    mju_user_error = &errorToStderr;
    return true;
  }();
  (void)routed;
}

struct Simulation::Impl {
  mjModel* m = nullptr;
  mjData* d = nullptr;
  int torso = -1, floor = -1;
  std::vector<LegIds> legs;

  ~Impl() {
    if (d) mj_deleteData(d);
    if (m) mj_deleteModel(m);
  }
};

double SimState::roll_rad() const {
  const Eigen::Matrix3d R = q_WB.toRotationMatrix();
  return std::atan2(R(2, 1), R(2, 2));
}
double SimState::pitch_rad() const {
  const Eigen::Matrix3d R = q_WB.toRotationMatrix();
  return -std::asin(std::clamp(R(2, 0), -1.0, 1.0));
}
double SimState::yaw_rad() const {
  const Eigen::Matrix3d R = q_WB.toRotationMatrix();
  return std::atan2(R(1, 0), R(0, 0));
}

Simulation::Simulation(const PhysicsRobot& robot)
    : robot_(robot), mjcf_(mjcfModel(robot)), impl_(std::make_unique<Impl>()) {
  routeMujocoMessages();
  // MuJoCo 2.2 reads XML from a file or from its virtual file system (mjVFS, ~2 MB: on the heap).
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  if (mj_makeEmptyFileVFS(vfs.get(), kModelName, static_cast<int>(mjcf_.size())) != 0)
    throw std::runtime_error("MuJoCo: cannot make a virtual file for the model");
  const int file = mj_findFileVFS(vfs.get(), kModelName);
  std::memcpy(vfs->filedata[file], mjcf_.data(), mjcf_.size());
  char error[1000] = "";
  impl_->m = mj_loadXML(kModelName, vfs.get(), error, sizeof error);
  mj_deleteVFS(vfs.get());
  if (!impl_->m) throw std::runtime_error(std::string("MuJoCo refused the generated model: ") + error);
  impl_->d = mj_makeData(impl_->m);
  const mjModel* m = impl_->m;
  impl_->torso = requireId(m, mjOBJ_BODY, "torso");
  impl_->floor = requireId(m, mjOBJ_GEOM, "floor");
  for (const PhysicsLeg& leg : robot_.legs) {
    LegIds ids{};
    for (int k = 0; k < 3; ++k) {
      const std::string joint = leg.name + "_q" + std::to_string(k + 1);
      const int j = requireId(m, mjOBJ_JOINT, joint);
      ids.qpos[k] = m->jnt_qposadr[j];
      ids.dof[k] = m->jnt_dofadr[j];
      ids.act[k] = requireId(m, mjOBJ_ACTUATOR, joint + "_servo");
    }
    ids.foot_geom = requireId(m, mjOBJ_GEOM, leg.name + "_foot");
    impl_->legs.push_back(ids);
  }
  std::vector<Eigen::Vector3d> home;
  for (const PhysicsLeg& leg : robot_.legs) home.push_back(leg.leg.home_rad);
  reset(Eigen::Vector2d::Zero(), 0.0, home);
}

Simulation::~Simulation() = default;

void Simulation::reset(const Eigen::Vector2d& xy_W_m, double yaw_rad,
                       const std::vector<Eigen::Vector3d>& q_rad) {
  if (q_rad.size() != robot_.legs.size())
    throw std::invalid_argument("Simulation::reset: one joint vector per leg expected");
  mjModel* m = impl_->m;
  mjData* d = impl_->d;
  mj_resetData(m, d);
  d->qpos[0] = xy_W_m.x();
  d->qpos[1] = xy_W_m.y();
  d->qpos[2] = standingBodyHeight(robot_, q_rad);
  d->qpos[3] = std::cos(yaw_rad / 2);
  d->qpos[4] = 0.0;
  d->qpos[5] = 0.0;
  d->qpos[6] = std::sin(yaw_rad / 2);
  for (std::size_t i = 0; i < q_rad.size(); ++i)
    for (int k = 0; k < 3; ++k) d->qpos[impl_->legs[i].qpos[k]] = q_rad[i](k);
  command(q_rad, std::vector<Eigen::Vector3d>(q_rad.size(), Eigen::Vector3d::Zero()));
  mj_forward(m, d);
}

void Simulation::command(const std::vector<Eigen::Vector3d>& q_rad,
                         const std::vector<Eigen::Vector3d>& qdot_rad_s) {
  mjData* d = impl_->d;
  // The servo's set point (model.cpp): q_cmd + (kv/kp) qdot_cmd, the speed
  // within the servo's max_speed.
  const PhysicsParams& p = robot_.physics;
  for (std::size_t i = 0; i < impl_->legs.size(); ++i)
    for (int k = 0; k < 3; ++k) {
      const double limit = robot_.servos.max_speed_rad_s(k);
      const double qdot = std::clamp(qdot_rad_s.at(i)(k), -limit, limit);
      d->ctrl[impl_->legs[i].act[k]] = q_rad.at(i)(k) + p.kv_N_m_s_rad / p.kp_N_m_rad * qdot;
    }
}

void Simulation::advanceTo(double t_end_s) {
  const double half_step = 0.5 * impl_->m->opt.timestep;
  do {
    const double before_s = impl_->d->time;
    mj_step(impl_->m, impl_->d);
    // On a bad acceleration MuJoCo resets the state to t = 0 and goes on:
    // the walk would never reach t_end_s.
    // Each value within its range, the robot file's masses, gains and step
    // can still be too stiff together for MuJoCo's explicit step (a servo of
    // kp 1e6 N m/rad at 1e4 N m on a link of grams): the input's, exit 2.
    if (impl_->d->warning[mjWARN_BADQACC].number > 0)
      throw ParamError(io::kPhysicsSection,
                       "masses, servo gains (physics.kp, physics.kv, servos.max_torque) and a "
                       "physics.timestep that MuJoCo can integrate together",
                       "a simulation that diverged at t = " + formatSignificant(before_s, 6) +
                           " s (NaN, inf or huge joint accelerations)");
  } while (impl_->d->time < t_end_s - half_step);
}

double Simulation::time() const { return impl_->d->time; }
double Simulation::timestep() const { return impl_->m->opt.timestep; }

SimState Simulation::state() const {
  const mjModel* m = impl_->m;
  const mjData* d = impl_->d;
  SimState s;
  s.t_s = d->time;
  s.p_WB_m = Eigen::Vector3d(d->qpos[0], d->qpos[1], d->qpos[2]);
  s.q_WB = Eigen::Quaterniond(d->qpos[3], d->qpos[4], d->qpos[5], d->qpos[6]).normalized();
  const int torso = impl_->torso;
  s.com_body_W_m = Eigen::Vector3d(d->xipos[3 * torso], d->xipos[3 * torso + 1], d->xipos[3 * torso + 2]);
  s.com_robot_W_m =
      Eigen::Vector3d(d->subtree_com[3 * torso], d->subtree_com[3 * torso + 1], d->subtree_com[3 * torso + 2]);
  const std::size_t n = impl_->legs.size();
  s.q_rad.resize(n);
  s.qdot_rad_s.resize(n);
  s.foot_W_m.resize(n);
  s.tau_N_m.resize(n);
  s.in_contact.assign(n, false);
  s.normal_force_N.assign(n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    const LegIds& ids = impl_->legs[i];
    for (int k = 0; k < 3; ++k) {
      s.q_rad[i](k) = d->qpos[ids.qpos[k]];
      s.qdot_rad_s[i](k) = d->qvel[ids.dof[k]];
      s.tau_N_m[i](k) = d->actuator_force[ids.act[k]];
    }
    const int g = ids.foot_geom;
    s.foot_W_m[i] = Eigen::Vector3d(d->geom_xpos[3 * g], d->geom_xpos[3 * g + 1], d->geom_xpos[3 * g + 2]);
  }
  for (int c = 0; c < d->ncon; ++c) {
    const mjContact& contact = d->contact[c];
    // Only contacts with the floor count; `other` is the geom touching it.
    std::optional<int> other;
    if (contact.geom1 == impl_->floor) other = contact.geom2;
    if (contact.geom2 == impl_->floor) other = contact.geom1;
    if (!other) continue;
    for (std::size_t i = 0; i < n; ++i) {
      if (impl_->legs[i].foot_geom != *other) continue;
      mjtNum force[6];
      mj_contactForce(m, d, c, force);
      s.in_contact[i] = true;
      s.normal_force_N[i] += force[0];
    }
  }
  return s;
}

double Simulation::bodyMass(const std::string& body) const {
  return impl_->m->body_mass[requireId(impl_->m, mjOBJ_BODY, body)];
}
Eigen::Vector3d Simulation::bodyInertia(const std::string& body) const {
  const int b = requireId(impl_->m, mjOBJ_BODY, body);
  return Eigen::Vector3d(impl_->m->body_inertia[3 * b], impl_->m->body_inertia[3 * b + 1],
                         impl_->m->body_inertia[3 * b + 2]);
}
Eigen::Vector2d Simulation::jointRange(const std::string& joint) const {
  const int j = requireId(impl_->m, mjOBJ_JOINT, joint);
  return Eigen::Vector2d(impl_->m->jnt_range[2 * j], impl_->m->jnt_range[2 * j + 1]);
}
bool Simulation::jointLimited(const std::string& joint) const {
  return impl_->m->jnt_limited[requireId(impl_->m, mjOBJ_JOINT, joint)] != 0;
}
double Simulation::geomFriction(const std::string& geom) const {
  return impl_->m->geom_friction[3 * requireId(impl_->m, mjOBJ_GEOM, geom)];
}
int Simulation::actuatorCount() const { return impl_->m->nu; }
const void* Simulation::model() const { return impl_->m; }
const void* Simulation::data() const { return impl_->d; }
void* Simulation::mutableData() { return impl_->d; }

std::vector<double> Simulation::positions() const {
  return std::vector<double>(impl_->d->qpos, impl_->d->qpos + impl_->m->nq);
}

void Simulation::setPositions(const std::vector<double>& qpos) {
  if (static_cast<int>(qpos.size()) != impl_->m->nq)
    throw std::invalid_argument("Simulation::setPositions: " + std::to_string(impl_->m->nq) + " numbers expected");
  std::copy(qpos.begin(), qpos.end(), impl_->d->qpos);
  mju_zero(impl_->d->qvel, impl_->m->nv);
  mj_forward(impl_->m, impl_->d);
}

}  // namespace quadtrack::physics
