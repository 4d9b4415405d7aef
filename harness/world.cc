#include "harness/world.h"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <mutex>

#include "harness/errors.h"

namespace servobench {
namespace {

// MuJoCo's default error handler exits the process; ours throws so that the command line
// can report it as one line. Warnings are counted in mjData and read by World::Warnings().
void ThrowingErrorHandler(const char* message) {
  throw EnvironmentError(std::string("MuJoCo error: ") + message);
}
void QuietWarningHandler(const char*) {}

void InstallHandlersOnce() {
  static std::once_flag once;
  std::call_once(once, [] {
    mju_user_error = ThrowingErrorHandler;
    mju_user_warning = QuietWarningHandler;
  });
}

constexpr const char* kWarningNames[mjNWARNING] = {
    "inertia", "contact_full", "constraint_full", "visual_geom_full",
    "bad_qpos", "bad_qvel", "bad_qacc", "bad_ctrl"};

std::string OneLine(std::string s) {
  for (char& c : s) {
    if (c == '\n' || c == '\r') c = ' ';
  }
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}

}  // namespace

std::string MujocoVersion() {
  const int v = mj_version();
  return std::to_string(v / 100) + "." + std::to_string(v / 10 % 10) + "." + std::to_string(v % 10);
}

std::unique_ptr<World> World::Load(const std::string& mjcf_path) {
  InstallHandlersOnce();
  if (!std::ifstream(mjcf_path).good()) {
    throw EnvironmentError("cannot read model file '" + mjcf_path + "'");
  }
  char error[1024] = "";
  mjModel* model = mj_loadXML(mjcf_path.c_str(), nullptr, error, sizeof(error));
  if (!model) {
    throw EnvironmentError("cannot load model '" + mjcf_path + "': " + OneLine(error));
  }
  std::unique_ptr<World> world(new World(mjcf_path, model));
  world->load_warning_ = OneLine(error);
  return world;
}

namespace {

// Each path's model, compiled once in this process and never changed, and the worlds made
// from it that are idle (at most one kept: a process runs one episode at a time).
struct CompiledModels {
  struct Entry {
    mjModel* pristine = nullptr;
    std::string load_warning;
    std::vector<std::unique_ptr<World>> idle;
  };
  std::mutex mutex;
  std::map<std::string, Entry> by_path;

  static CompiledModels& Get() {
    static auto* models = new CompiledModels();   // never destroyed: worlds may go back at exit
    return *models;
  }
};

}  // namespace

std::shared_ptr<World> World::Compiled(const std::string& mjcf_path) {
  CompiledModels& models = CompiledModels::Get();
  std::unique_ptr<World> world;
  {
    std::lock_guard<std::mutex> lock(models.mutex);
    CompiledModels::Entry& entry = models.by_path[mjcf_path];
    if (!entry.pristine) {
      std::unique_ptr<World> loaded = Load(mjcf_path);   // its errors, before anything is kept
      entry.pristine = mj_copyModel(nullptr, loaded->model_);
      entry.load_warning = loaded->load_warning_;
      entry.idle.push_back(std::move(loaded));
    }
    if (!entry.idle.empty()) {
      world = std::move(entry.idle.back());
      entry.idle.pop_back();
      world->ResetFrom(entry.pristine);
    } else {
      world.reset(new World(mjcf_path, mj_copyModel(nullptr, entry.pristine)));
      world->load_warning_ = entry.load_warning;
    }
  }
  return std::shared_ptr<World>(world.release(), [](World* w) {
    CompiledModels& models = CompiledModels::Get();
    std::lock_guard<std::mutex> lock(models.mutex);
    std::vector<std::unique_ptr<World>>& idle = models.by_path[w->path()].idle;
    if (idle.empty()) idle.emplace_back(w); else delete w;
  });
}

void World::ResetFrom(const mjModel* pristine) {
  mj_copyModel(model_, pristine);   // the same sizes: copied into this model's buffers
  mj_resetData(model_, data_);
  mj_forward(model_, data_);
}

World::World(std::string path, mjModel* model) : path_(std::move(path)), model_(model) {
  static std::atomic<long> next_serial{1};
  serial_ = next_serial++;
  data_ = mj_makeData(model_);
  for (int j = 0; j < model_->njnt; ++j) {
    const int type = model_->jnt_type[j];
    if (type == mjJNT_HINGE || type == mjJNT_SLIDE) {
      compensated_dofs_.push_back(model_->jnt_dofadr[j]);
    }
  }
  mj_forward(model_, data_);
}

World::~World() {
  mj_deleteData(data_);
  mj_deleteModel(model_);
}

int World::IdOrThrow(int type, const std::string& name, const char* what) const {
  const int id = mj_name2id(model_, type, name.c_str());
  if (id >= 0) return id;
  int count = 0;
  switch (type) {
    case mjOBJ_JOINT: count = model_->njnt; break;
    case mjOBJ_SITE: count = model_->nsite; break;
    case mjOBJ_CAMERA: count = model_->ncam; break;
    case mjOBJ_BODY: count = model_->nbody; break;
    case mjOBJ_ACTUATOR: count = model_->nu; break;
    case mjOBJ_GEOM: count = model_->ngeom; break;
    case mjOBJ_EQUALITY: count = model_->neq; break;
    case mjOBJ_MATERIAL: count = model_->nmat; break;
    case mjOBJ_LIGHT: count = model_->nlight; break;
  }
  std::string known;
  for (int i = 0; i < count; ++i) {
    const char* n = mj_id2name(model_, type, i);
    if (n && *n) known += (known.empty() ? "" : ", ") + std::string(n);
  }
  throw UsageError("unknown " + std::string(what) + " '" + name + "' in model '" + path_ +
                   "' (known: " + known + ")");
}

int World::JointId(const std::string& name) const {
  return IdOrThrow(mjOBJ_JOINT, name, "joint");
}
int World::SiteId(const std::string& name) const { return IdOrThrow(mjOBJ_SITE, name, "site"); }
int World::CameraId(const std::string& name) const {
  return IdOrThrow(mjOBJ_CAMERA, name, "camera");
}
int World::BodyId(const std::string& name) const { return IdOrThrow(mjOBJ_BODY, name, "body"); }
int World::ActuatorId(const std::string& name) const {
  return IdOrThrow(mjOBJ_ACTUATOR, name, "actuator");
}
int World::GeomId(const std::string& name) const { return IdOrThrow(mjOBJ_GEOM, name, "geom"); }
int World::EqualityId(const std::string& name) const {
  return IdOrThrow(mjOBJ_EQUALITY, name, "equality");
}

Eigen::Isometry3d World::GeomPose(int g) const {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(data_->geom_xmat + 9 * g);
  X.translation() = Eigen::Map<const Eigen::Vector3d>(data_->geom_xpos + 3 * g);
  return X;
}

Eigen::Vector3d World::GeomSize(int g) const {
  return Eigen::Map<const Eigen::Vector3d>(model_->geom_size + 3 * g);
}

void World::SetFreeBodyPose(int body, const Eigen::Isometry3d& X_WB) {
  const int joint = model_->body_jntadr[body];
  if (joint < 0 || model_->jnt_type[joint] != mjJNT_FREE) {
    throw UsageError(std::string("body ") + mj_id2name(model_, mjOBJ_BODY, body) + " has no free joint");
  }
  const int q = model_->jnt_qposadr[joint], v = model_->jnt_dofadr[joint];
  const Eigen::Quaterniond r(X_WB.linear());
  const double pose[7] = {X_WB.translation().x(), X_WB.translation().y(), X_WB.translation().z(),
                          r.w(), r.x(), r.y(), r.z()};
  for (int i = 0; i < 7; ++i) data_->qpos[q + i] = pose[i];
  for (int i = 0; i < 6; ++i) data_->qvel[v + i] = 0;
  mj_forward(model_, data_);
}

void World::SetMocapPose(int body, const Eigen::Isometry3d& X_WB) {
  const int mocap = model_->body_mocapid[body];
  if (mocap < 0) throw UsageError(std::string("body ") + mj_id2name(model_, mjOBJ_BODY, body) + " is not a mocap body");
  const Eigen::Quaterniond r(X_WB.linear());
  for (int i = 0; i < 3; ++i) data_->mocap_pos[3 * mocap + i] = X_WB.translation()[i];
  const double quat[4] = {r.w(), r.x(), r.y(), r.z()};
  for (int i = 0; i < 4; ++i) data_->mocap_quat[4 * mocap + i] = quat[i];
  mj_forward(model_, data_);
}

void World::SetGeomMaterial(int g, const std::string& material) {
  model_->geom_matid[g] = IdOrThrow(mjOBJ_MATERIAL, material, "material");
}

void World::SetLight(int light, double diffuse, const Eigen::Vector3d& direction_W) {
  const Eigen::Vector3d d = direction_W.normalized();
  for (int i = 0; i < 3; ++i) {
    model_->light_diffuse[3 * light + i] = static_cast<float>(diffuse);
    model_->light_dir[3 * light + i] = d[i];
  }
  mj_forward(model_, data_);
}

void World::SetHeadlight(double ambient, double diffuse) {
  for (int i = 0; i < 3; ++i) {
    model_->vis.headlight.ambient[i] = static_cast<float>(ambient);
    model_->vis.headlight.diffuse[i] = static_cast<float>(diffuse);
  }
}

void World::ScaleLighting(double factor) {
  for (int i = 0; i < 3 * model_->nlight; ++i) {
    model_->light_diffuse[i] *= static_cast<float>(factor);
    model_->light_ambient[i] *= static_cast<float>(factor);
  }
  for (int i = 0; i < 3; ++i) {
    model_->vis.headlight.ambient[i] *= static_cast<float>(factor);
    model_->vis.headlight.diffuse[i] *= static_cast<float>(factor);
  }
}

const char* World::CameraName(int camera_id) const { return mj_id2name(model_, mjOBJ_CAMERA, camera_id); }

double World::RayDistance(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, int exclude_camera_id) const {
  // from 5 cm ahead: the camera sits inside its rig's geoms (in bodies below the camera's)
  constexpr double kAhead = 0.05;
  const Eigen::Vector3d start = origin + kAhead * direction;
  const mjtNum p[3] = {start.x(), start.y(), start.z()};
  const mjtNum v[3] = {direction.x(), direction.y(), direction.z()};
  int geom = -1;
  const mjtNum d = mj_ray(model_, data_, p, v, nullptr, 1, model_->cam_bodyid[exclude_camera_id], &geom);
  return geom >= 0 && d >= 0 ? kAhead + d : 100.0;
}

int World::LightId(const std::string& name) const { return IdOrThrow(mjOBJ_LIGHT, name, "light"); }

void World::SetGeomPlacement(int g, const Eigen::Vector3d& p_BG, const Eigen::Vector3d& size) {
  for (int i = 0; i < 3; ++i) {
    model_->geom_pos[3 * g + i] = p_BG[i];
    model_->geom_size[3 * g + i] = size[i];
  }
  // the bounding sphere MuJoCo's compiler gives each primitive (engine_setconst.c)
  double rbound = 0;
  switch (model_->geom_type[g]) {
    case mjGEOM_SPHERE: rbound = size[0]; break;
    case mjGEOM_CAPSULE: rbound = size[0] + size[1]; break;
    case mjGEOM_CYLINDER: rbound = std::sqrt(size[0] * size[0] + size[1] * size[1]); break;
    case mjGEOM_BOX: rbound = size.norm(); break;
    default: throw UsageError(std::string("geom ") + mj_id2name(model_, mjOBJ_GEOM, g) + " is not a primitive that can be resized");
  }
  model_->geom_rbound[g] = rbound;
  model_->geom_sameframe[g] = 0;   // its own pose from now on, not its body's frame
}

Eigen::Vector3d World::GeomLocalPosition(int g) const {
  return Eigen::Map<const Eigen::Vector3d>(model_->geom_pos + 3 * g);
}

void World::Weld(int eq, const Eigen::Isometry3d& X_12) {
  if (model_->eq_type[eq] != mjEQ_WELD) {
    throw UsageError(std::string("equality ") + mj_id2name(model_, mjOBJ_EQUALITY, eq) + " is not a weld");
  }
  const Eigen::Quaterniond q(X_12.linear());
  double* e = model_->eq_data + mjNEQDATA * eq;   // 2.2.2 weld: anchor(3) relpos(3) relquat(4) torquescale
  for (int i = 0; i < 3; ++i) e[i] = 0;
  for (int i = 0; i < 3; ++i) e[3 + i] = X_12.translation()[i];
  e[6] = q.w();
  e[7] = q.x();
  e[8] = q.y();
  e[9] = q.z();
  model_->eq_active[eq] = 1;
  mj_forward(model_, data_);
}

void World::Release(int eq) { model_->eq_active[eq] = 0; }

double World::ContactForceOn(int body, int holder) const {
  auto held = [&](int b) {   // b is the holder or below it
    for (; b > 0; b = model_->body_parentid[b]) {
      if (b == holder) return true;
    }
    return false;
  };
  double worst = 0;
  for (int i = 0; i < data_->ncon; ++i) {
    const mjContact& c = data_->contact[i];
    const int b1 = model_->geom_bodyid[c.geom1], b2 = model_->geom_bodyid[c.geom2];
    if (b1 != body && b2 != body) continue;
    if (held(b1 == body ? b2 : b1)) continue;
    mjtNum f[6];
    mj_contactForce(model_, data_, i, f);
    worst = std::max(worst, std::abs(f[0]));
  }
  return worst;
}

bool World::HasCamera(const std::string& name) const {
  return mj_name2id(model_, mjOBJ_CAMERA, name.c_str()) >= 0;
}

void World::ResetToKeyframe(const std::string& name) {
  const int key = mj_name2id(model_, mjOBJ_KEY, name.c_str());
  if (key < 0) throw UsageError("model '" + path_ + "' has no keyframe '" + name + "'");
  mj_resetDataKeyframe(model_, data_, key);
  mj_forward(model_, data_);
}

void World::SetJointPositions(const std::vector<std::string>& joints,
                              const Eigen::VectorXd& q) {
  if (static_cast<int>(joints.size()) != q.size()) {
    throw std::invalid_argument("SetJointPositions: " + std::to_string(joints.size()) +
                                " joints but " + std::to_string(q.size()) + " values");
  }
  for (size_t i = 0; i < joints.size(); ++i) {
    const int j = JointId(joints[i]);
    data_->qpos[model_->jnt_qposadr[j]] = q[static_cast<int>(i)];
    data_->qvel[model_->jnt_dofadr[j]] = 0;
  }
  mj_forward(model_, data_);
}

void World::SetControl(const std::string& actuator, double value) {
  data_->ctrl[ActuatorId(actuator)] = value;
}

void World::Step(int n) {
  for (int i = 0; i < n; ++i) {
    mj_step1(model_, data_);
    for (int dof : compensated_dofs_) data_->qfrc_applied[dof] = data_->qfrc_bias[dof];
    mj_step2(model_, data_);
  }
  mj_forward(model_, data_);
}

void World::Forward() { mj_forward(model_, data_); }

double World::time() const { return data_->time; }
double World::timestep() const { return model_->opt.timestep; }

Eigen::Isometry3d World::SitePose(int site_id) const {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(
      data_->site_xmat + 9 * site_id);
  X.translation() = Eigen::Map<const Eigen::Vector3d>(data_->site_xpos + 3 * site_id);
  return X;
}

Eigen::Isometry3d World::BodyPose(int body_id) const {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(
      data_->xmat + 9 * body_id);
  X.translation() = Eigen::Map<const Eigen::Vector3d>(data_->xpos + 3 * body_id);
  return X;
}

double World::JointPosition(int joint_id) const {
  return data_->qpos[model_->jnt_qposadr[joint_id]];
}

std::vector<std::string> World::Warnings() const {
  std::vector<std::string> out;
  for (int i = 0; i < mjNWARNING; ++i) {
    if (data_->warning[i].number > 0) {
      out.push_back(std::string(kWarningNames[i]) + " (" +
                    std::to_string(data_->warning[i].number) + ")");
    }
  }
  return out;
}

}  // namespace servobench
