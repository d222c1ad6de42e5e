// extern "C" shim over Bullet's Featherstone multibody world (double precision).
// Plain-data structs only, so the Rust side can mirror them with #[repr(C)].
#pragma once
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct SimWorld SimWorld;

typedef struct {
  double gravity[3];
  double dt;
  int32_t solver_iterations;
  double erp;            // non-contact constraints (joint limits)
  double contact_erp;    // Bullet's erp2
  double friction_erp;
  double linear_slop;
  double warmstarting_factor;
  double least_squares_residual_threshold;
  double collision_margin;
} SimWorldSettings;

enum { SIM_JOINT_FIXED = 0, SIM_JOINT_REVOLUTE = 1 };
enum { SIM_SHAPE_BOX = 0, SIM_SHAPE_CYLINDER = 1, SIM_SHAPE_SPHERE = 2 };

// A rigid-body pose: position and unit quaternion (x, y, z, w).
typedef struct {
  double p[3];
  double q[4];
} SimPose;

typedef struct {
  int32_t parent;          // -1: the base
  int32_t joint_type;      // SIM_JOINT_*
  double mass;
  double inertia_diag[3];  // principal moments, in the inertial frame
  SimPose inertial;        // principal inertial frame in the link frame
  SimPose joint;           // child link frame in the parent link frame (q = 0)
  double axis[3];          // joint axis in the child link frame
  int32_t has_limit;
  double lower, upper;
} SimLinkDesc;

typedef struct {
  int32_t link;            // -1: the base
  int32_t shape;           // SIM_SHAPE_*
  SimPose origin;          // in the link frame; cylinders along local z
  double dims[3];          // box: full size; cylinder: radius, length; sphere: radius
} SimShapeDesc;

typedef struct {
  double base_mass;
  double base_inertia_diag[3];
  SimPose base_inertial;
  int32_t num_links;
  const SimLinkDesc* links;
  int32_t num_shapes;
  const SimShapeDesc* shapes;
  double friction;
  double max_coordinate_velocity;
  int32_t self_collision;
} SimRobotDesc;

typedef struct {
  int32_t link;            // robot link index, -1 base
  int32_t terrain;         // terrain body index
  double position_world[3];// point on the robot surface
  double normal_world[3];  // unit, from the terrain onto the robot
  double distance;         // negative: penetration
  double normal_force;     // [N], from the last step's impulse
  double friction_force_world[3];  // [N], on the robot
} SimContact;

SimWorld* sim_world_new(const SimWorldSettings* settings);
void sim_world_free(SimWorld* w);
// Static terrain box; returns its terrain index or -1.
int32_t sim_world_add_box(SimWorld* w, const SimPose* pose, const double size[3], double friction);
// Builds the floating-base robot (one per world). Returns 0 on success.
int32_t sim_world_add_robot(SimWorld* w, const SimRobotDesc* desc);

int32_t sim_robot_num_links(const SimWorld* w);
// Base (link frame) pose and twist at the link-frame origin, world axes.
void sim_robot_set_base(SimWorld* w, const SimPose* pose, const double lin_vel[3], const double ang_vel[3]);
void sim_robot_get_base(const SimWorld* w, SimPose* pose, double lin_vel[3], double ang_vel[3]);
// Arrays of num_links entries (fixed links read 0 and ignore writes).
void sim_robot_set_joints(SimWorld* w, const double* q, const double* qd);
void sim_robot_get_joints(const SimWorld* w, double* q, double* qd);
// Torques applied in the next step (num_links entries).
void sim_robot_set_joint_torques(SimWorld* w, const double* tau);
// External force (world) at a point (world) on a link, for the next step only.
void sim_robot_add_external_force(SimWorld* w, int32_t link, const double force_world[3], const double point_world[3]);
// External torque (world) on a link, for the next step only.
void sim_robot_add_external_torque(SimWorld* w, int32_t link, const double torque_world[3]);
// Link frame (URDF) pose in world; link -1 is the base.
void sim_robot_link_pose(const SimWorld* w, int32_t link, SimPose* pose);
// Total mass, CoM, CoM velocity, linear momentum and angular momentum about the world origin.
void sim_robot_momentum(const SimWorld* w, double* mass, double com[3], double com_vel[3], double lin[3], double ang[3]);

void sim_world_step(SimWorld* w);
// Contacts between the robot and the terrain after the last step; returns how many were written.
int32_t sim_world_contacts(const SimWorld* w, SimContact* out, int32_t capacity);

#ifdef __cplusplus
}
#endif
