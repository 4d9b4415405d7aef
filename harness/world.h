#pragma once
// A loaded MuJoCo model and its simulation state. The mjModel is fixed for the World's
// lifetime apart from run-time camera settings (zoom); mjData is the episode state.

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

struct mjModel_;
struct mjData_;

namespace servobench {

/// MuJoCo's version as "2.2.2".
std::string MujocoVersion();

class World {
 public:
  /// Loads an MJCF file. Throws EnvironmentError naming the file and carrying MuJoCo's
  /// parser message when the file is missing or does not compile.
  static std::unique_ptr<World> Load(const std::string& mjcf_path);
  /// The same world, from a model compiled once per process: the first call for a path
  /// compiles it (as Load, with Load's errors) and keeps that model pristine; each call
  /// then gives a world whose model is a copy of it and whose data is fresh, taking back
  /// an idle one when there is one (its model copied over again, its data reset). What an
  /// episode changed in its model (a geom's size, the lights) is undone there. The world
  /// goes back when the last shared_ptr to it goes.
  static std::shared_ptr<World> Compiled(const std::string& mjcf_path);
  ~World();
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  const std::string& path() const { return path_; }
  /// A number unique to this World within the process (renderers key GPU state on it).
  long serial() const { return serial_; }
  const mjModel_* model() const { return model_; }
  mjModel_* mutable_model() { return model_; }
  const mjData_* data() const { return data_; }
  mjData_* mutable_data() { return data_; }

  /// Resets the state to a named keyframe (qpos, qvel, ctrl, act) and runs mj_forward.
  void ResetToKeyframe(const std::string& name);
  /// Writes joint positions (hinge and slide joints only) by name, zeroes their
  /// velocities and runs mj_forward.
  void SetJointPositions(const std::vector<std::string>& joints, const Eigen::VectorXd& q);
  /// Sets an actuator's control, by actuator name.
  void SetControl(const std::string& actuator, double value);

  /// Advances n physics steps with gravity compensation on every hinge and slide joint
  /// (qfrc_applied = qfrc_bias between mj_step1 and mj_step2), then brings positions,
  /// cameras and sites up to date (mj_forward) so they match the new state.
  void Step(int n = 1);
  /// Recomputes everything derived from the state (after editing it by hand).
  void Forward();

  double time() const;
  double timestep() const;

  /// Ids by name; throw UsageError listing what exists when the name is unknown.
  int JointId(const std::string& name) const;
  int SiteId(const std::string& name) const;
  int CameraId(const std::string& name) const;
  int BodyId(const std::string& name) const;
  int ActuatorId(const std::string& name) const;
  int GeomId(const std::string& name) const;
  int EqualityId(const std::string& name) const;
  bool HasCamera(const std::string& name) const;

  Eigen::Isometry3d SitePose(int site_id) const;    // X_WS
  Eigen::Isometry3d BodyPose(int body_id) const;    // X_WB
  double JointPosition(int joint_id) const;
  Eigen::Isometry3d GeomPose(int geom_id) const;    // X_WG
  Eigen::Vector3d GeomSize(int geom_id) const;      // MuJoCo's size: half extents for a box

  /// Puts a body with a free joint at X_WB at rest and runs mj_forward. Throws UsageError
  /// when the body has no free joint.
  void SetFreeBodyPose(int body_id, const Eigen::Isometry3d& X_WB);
  /// Puts a mocap body at X_WB and runs mj_forward (a kinematic body: it goes exactly
  /// where it is put). Throws UsageError when the body is not a mocap body.
  void SetMocapPose(int body_id, const Eigen::Isometry3d& X_WB);
  /// Moves and resizes a geom within its body (p_BG, MuJoCo's size), keeping its bounding
  /// sphere (the broad phase's) right; for scene variants built at load time (a
  /// target's layout, a hole's clearance). Takes effect at the next mj_forward.
  void SetGeomPlacement(int geom_id, const Eigen::Vector3d& p_BG, const Eigen::Vector3d& size);
  Eigen::Vector3d GeomLocalPosition(int geom_id) const;   // p_BG
  /// Gives a geom a material of the model (a texture chosen at load time).
  void SetGeomMaterial(int geom_id, const std::string& material);

  /// The scene's lighting: the diffuse intensity (grey) and direction (in W, normalised)
  /// of light light_id, and the headlight's ambient and diffuse intensity. The renderer
  /// reads them at each render; the direction takes effect at the next mj_forward.
  void SetLight(int light_id, double diffuse, const Eigen::Vector3d& direction_W);
  void SetHeadlight(double ambient, double diffuse);
  /// Every light's and the headlight's diffuse and ambient intensity times `factor` (a
  /// light change during an episode); specular is left as it is.
  void ScaleLighting(double factor);
  int LightId(const std::string& name) const;
  const char* CameraName(int camera_id) const;
  /// The distance from `origin` along the unit `direction` (in W) to the first visible
  /// geom beyond 5 cm (a camera sits inside its rig's geoms), the body of camera
  /// exclude_camera_id left out; 100 m when none.
  double RayDistance(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, int exclude_camera_id) const;

  /// A weld equality (body 1 to body 2) holding X_12, the pose body 2 has in body 1 now,
  /// switched on; mj_forward. Throws UsageError when it is not a weld.
  void Weld(int equality_id, const Eigen::Isometry3d& X_12);
  /// Switches an equality constraint off (a released grasp).
  void Release(int equality_id);
  /// The largest normal contact force on a body (N) from anything outside the subtree of
  /// body `holder` (its own fingers do not count).
  double ContactForceOn(int body_id, int holder_body_id) const;

  /// What MuJoCo's compiler warned about while loading (empty when it said nothing).
  const std::string& load_warning() const { return load_warning_; }
  /// MuJoCo's warnings raised since the last reset, as "NAME (count)" strings; empty when
  /// the simulation is healthy.
  std::vector<std::string> Warnings() const;
  /// The number of degrees of freedom with gravity compensation (all hinge and slide).
  int CompensatedDofCount() const { return static_cast<int>(compensated_dofs_.size()); }

 private:
  World(std::string path, mjModel_* model);
  // the model and data as a fresh world's (Compiled's reuse)
  void ResetFrom(const mjModel_* pristine);
  int IdOrThrow(int type, const std::string& name, const char* what) const;

  std::string path_;
  std::string load_warning_;
  long serial_ = 0;
  mjModel_* model_ = nullptr;
  mjData_* data_ = nullptr;
  std::vector<int> compensated_dofs_;
};

}  // namespace servobench
