// Bullet Featherstone world for one floating-base robot on static terrain.
// The robot's Bullet link frames are principal-inertia (COM) frames; the
// shim converts to and from the URDF link frames at its boundary.
#include "shim.h"

#include <btBulletDynamicsCommon.h>
#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyConstraintSolver.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <BulletDynamics/Featherstone/btMultiBodyJointLimitConstraint.h>
#include <BulletDynamics/Featherstone/btMultiBodyLinkCollider.h>

#include <cmath>
#include <vector>

namespace {

const int kGroupTerrain = 1 << 1;
const int kGroupRobot = 1 << 6;

btTransform to_bt(const SimPose& p) {
  return btTransform(btQuaternion(p.q[0], p.q[1], p.q[2], p.q[3]), btVector3(p.p[0], p.p[1], p.p[2]));
}

void from_bt(const btTransform& t, SimPose* out) {
  const btVector3& o = t.getOrigin();
  btQuaternion q = t.getRotation();
  out->p[0] = o.x();
  out->p[1] = o.y();
  out->p[2] = o.z();
  out->q[0] = q.x();
  out->q[1] = q.y();
  out->q[2] = q.z();
  out->q[3] = q.w();
}

btVector3 v3(const double* v) { return btVector3(v[0], v[1], v[2]); }
void put(const btVector3& v, double* out) {
  out[0] = v.x();
  out[1] = v.y();
  out[2] = v.z();
}

}  // namespace

struct SimWorld {
  SimWorldSettings settings;
  btDefaultCollisionConfiguration* config = nullptr;
  btCollisionDispatcher* dispatcher = nullptr;
  btBroadphaseInterface* broadphase = nullptr;
  btMultiBodyConstraintSolver* solver = nullptr;
  btMultiBodyDynamicsWorld* world = nullptr;

  std::vector<btCollisionShape*> shapes;
  std::vector<btCollisionObject*> terrain;

  btMultiBody* robot = nullptr;
  std::vector<btMultiBodyLinkCollider*> colliders;
  std::vector<btMultiBodyConstraint*> limits;
  // Per limit: its link, range, and whether it is in the world now.
  std::vector<int> limit_link;
  std::vector<double> limit_lower, limit_upper;
  std::vector<char> limit_active;
  double limit_margin = 0.0;
  // COM frame -> URDF link frame, per Bullet link index + 1 (0 = base).
  std::vector<btTransform> com_to_link;
  std::vector<int> joint_type;
  std::vector<double> torque;

  // Scratch, sized once.
  mutable std::vector<btQuaternion> world_to_local;
  mutable std::vector<btVector3> com_world;
  mutable std::vector<btVector3> omega_local, vel_local;
  btAlignedObjectArray<btQuaternion> scratch_q;
  btAlignedObjectArray<btVector3> scratch_m;

  // World transform of the COM frame of link i (-1 = base), from the current state.
  void update_frames() const {
    const int n = robot->getNumLinks();
    world_to_local[0] = robot->getWorldToBaseRot();
    com_world[0] = robot->getBasePos();
    for (int k = 0; k < n; ++k) {
      const int parent = robot->getParent(k);
      world_to_local[k + 1] = robot->getParentToLocalRot(k) * world_to_local[parent + 1];
      com_world[k + 1] = com_world[parent + 1] + quatRotate(world_to_local[k + 1].inverse(), robot->getRVector(k));
    }
  }

  btTransform com_frame(int link) const {
    return btTransform(world_to_local[link + 1].inverse(), com_world[link + 1]);
  }
};

extern "C" {

SimWorld* sim_world_new(const SimWorldSettings* s) {
  SimWorld* w = new SimWorld();
  w->settings = *s;
  w->config = new btDefaultCollisionConfiguration();
  w->dispatcher = new btCollisionDispatcher(w->config);
  w->broadphase = new btDbvtBroadphase();
  w->solver = new btMultiBodyConstraintSolver();
  w->world = new btMultiBodyDynamicsWorld(w->dispatcher, w->broadphase, w->solver, w->config);
  w->world->setGravity(v3(s->gravity));
  btContactSolverInfo& info = w->world->getSolverInfo();
  info.m_numIterations = s->solver_iterations;
  info.m_erp = s->erp;
  info.m_erp2 = s->contact_erp;
  info.m_frictionERP = s->friction_erp;
  info.m_linearSlop = s->linear_slop;
  info.m_warmstartingFactor = s->warmstarting_factor;
  info.m_leastSquaresResidualThreshold = s->least_squares_residual_threshold;
  info.m_minimumSolverBatchSize = 0;
  info.m_restitution = 0;
  info.m_splitImpulse = false;
  return w;
}

void sim_world_free(SimWorld* w) {
  if (!w) return;
  for (size_t i = 0; i < w->limits.size(); ++i) {
    if (w->limit_active[i]) w->world->removeMultiBodyConstraint(w->limits[i]);
    delete w->limits[i];
  }
  for (btMultiBodyLinkCollider* c : w->colliders) {
    w->world->removeCollisionObject(c);
    delete c;
  }
  if (w->robot) {
    w->world->removeMultiBody(w->robot);
    delete w->robot;
  }
  for (btCollisionObject* o : w->terrain) {
    w->world->removeCollisionObject(o);
    delete o;
  }
  for (btCollisionShape* s : w->shapes) delete s;
  delete w->world;
  delete w->solver;
  delete w->broadphase;
  delete w->dispatcher;
  delete w->config;
  delete w;
}

int32_t sim_world_add_box(SimWorld* w, const SimPose* pose, const double size[3], double friction) {
  if (!(size[0] > 0 && size[1] > 0 && size[2] > 0)) return -1;
  btBoxShape* box = new btBoxShape(btVector3(size[0] / 2, size[1] / 2, size[2] / 2));
  box->setMargin(w->settings.collision_margin);
  w->shapes.push_back(box);
  btCollisionObject* o = new btCollisionObject();
  o->setCollisionShape(box);
  o->setWorldTransform(to_bt(*pose));
  o->setFriction(friction);
  o->setRestitution(0);
  o->setCollisionFlags(o->getCollisionFlags() | btCollisionObject::CF_STATIC_OBJECT);
  o->setUserIndex(int(w->terrain.size()));
  w->world->addCollisionObject(o, kGroupTerrain, kGroupRobot);
  w->terrain.push_back(o);
  return int32_t(w->terrain.size() - 1);
}

static btCollisionShape* make_shape(SimWorld* w, const SimShapeDesc& d) {
  btCollisionShape* s = nullptr;
  switch (d.shape) {
    case SIM_SHAPE_BOX:
      s = new btBoxShape(btVector3(d.dims[0] / 2, d.dims[1] / 2, d.dims[2] / 2));
      break;
    case SIM_SHAPE_CYLINDER:
      s = new btCylinderShapeZ(btVector3(d.dims[0], d.dims[0], d.dims[1] / 2));
      break;
    case SIM_SHAPE_SPHERE:
      s = new btSphereShape(d.dims[0]);
      break;
    default:
      return nullptr;
  }
  if (d.shape != SIM_SHAPE_SPHERE) s->setMargin(w->settings.collision_margin);
  w->shapes.push_back(s);
  return s;
}

int32_t sim_world_add_robot(SimWorld* w, const SimRobotDesc* d) {
  if (w->robot) return 1;
  const int n = d->num_links;
  for (int i = 0; i < n; ++i) {
    if (d->links[i].parent < -1 || d->links[i].parent >= i) return 2;  // parents first
  }
  btMultiBody* mb = new btMultiBody(n, d->base_mass, v3(d->base_inertia_diag), false, false);
  w->robot = mb;
  w->com_to_link.resize(n + 1);
  w->joint_type.resize(n);
  w->torque.assign(n, 0.0);
  w->com_to_link[0] = to_bt(d->base_inertial).inverse();

  std::vector<btTransform> link_to_com(n + 1);
  link_to_com[0] = to_bt(d->base_inertial);
  for (int i = 0; i < n; ++i) {
    const SimLinkDesc& l = d->links[i];
    const btTransform inertial = to_bt(l.inertial);  // T_link_com
    link_to_com[i + 1] = inertial;
    w->com_to_link[i + 1] = inertial.inverse();
    // Joint frame (= child link frame) seen from the parent COM frame and the child COM frame.
    const btTransform offset_in_parent = link_to_com[l.parent + 1].inverse() * to_bt(l.joint);
    const btTransform offset_in_child = inertial.inverse();
    const btQuaternion rot_parent_to_this = offset_in_child.getRotation() * offset_in_parent.getRotation().inverse();
    w->joint_type[i] = l.joint_type;
    if (l.joint_type == SIM_JOINT_REVOLUTE) {
      const btVector3 axis = quatRotate(offset_in_child.getRotation(), v3(l.axis));
      mb->setupRevolute(i, l.mass, v3(l.inertia_diag), l.parent, rot_parent_to_this, axis,
                        offset_in_parent.getOrigin(), -offset_in_child.getOrigin(), true);
    } else {
      mb->setupFixed(i, l.mass, v3(l.inertia_diag), l.parent, rot_parent_to_this,
                     offset_in_parent.getOrigin(), -offset_in_child.getOrigin());
    }
  }
  mb->finalizeMultiDof();
  mb->setLinearDamping(0);
  mb->setAngularDamping(0);
  mb->setCanSleep(false);
  mb->setHasSelfCollision(d->self_collision != 0);
  mb->setMaxCoordinateVelocity(d->max_coordinate_velocity);
  // A joint moves at most max_coordinate_velocity * dt per step, so a limit
  // row farther away than that cannot act this step (its speculative bound
  // is slack). Twice that margin keeps only the rows that can matter in the
  // solver, which otherwise iterates two idle rows per joint.
  w->limit_margin = 2.0 * d->max_coordinate_velocity * w->settings.dt;
  mb->setBaseWorldTransform(btTransform::getIdentity() * to_bt(d->base_inertial));
  w->world->addMultiBody(mb);

  // One compound collider per link that has shapes, placed at the COM frame.
  const int mask = kGroupTerrain | (d->self_collision ? kGroupRobot : 0);
  std::vector<btCompoundShape*> compounds(n + 1, nullptr);
  for (int s = 0; s < d->num_shapes; ++s) {
    const SimShapeDesc& sd = d->shapes[s];
    if (sd.link < -1 || sd.link >= n) return 3;
    btCollisionShape* shape = make_shape(w, sd);
    if (!shape) return 4;
    btCompoundShape*& c = compounds[sd.link + 1];
    if (!c) {
      c = new btCompoundShape();
      w->shapes.push_back(c);
    }
    c->addChildShape(w->com_to_link[sd.link + 1] * to_bt(sd.origin), shape);
  }
  w->world_to_local.resize(n + 1);
  w->com_world.resize(n + 1);
  w->omega_local.resize(n + 1);
  w->vel_local.resize(n + 1);
  w->update_frames();
  for (int link = -1; link < n; ++link) {
    btCompoundShape* c = compounds[link + 1];
    if (!c) continue;
    btMultiBodyLinkCollider* col = new btMultiBodyLinkCollider(mb, link);
    col->setCollisionShape(c);
    col->setWorldTransform(w->com_frame(link));
    col->setFriction(d->friction);
    col->setRestitution(0);
    w->world->addCollisionObject(col, kGroupRobot, mask);
    if (link < 0) {
      mb->setBaseCollider(col);
    } else {
      mb->getLink(link).m_collider = col;
    }
    w->colliders.push_back(col);
  }
  for (int i = 0; i < n; ++i) {
    const SimLinkDesc& l = d->links[i];
    if (l.joint_type == SIM_JOINT_REVOLUTE && l.has_limit) {
      btMultiBodyJointLimitConstraint* c = new btMultiBodyJointLimitConstraint(mb, i, l.lower, l.upper);
      w->world->addMultiBodyConstraint(c);
      w->limits.push_back(c);
      w->limit_link.push_back(i);
      w->limit_lower.push_back(l.lower);
      w->limit_upper.push_back(l.upper);
      w->limit_active.push_back(1);
    }
  }
  return 0;
}

int32_t sim_robot_num_links(const SimWorld* w) { return w->robot ? w->robot->getNumLinks() : 0; }

void sim_robot_set_base(SimWorld* w, const SimPose* pose, const double lin_vel[3], const double ang_vel[3]) {
  btMultiBody* mb = w->robot;
  const btTransform link = to_bt(*pose);
  const btTransform com = link * w->com_to_link[0].inverse();
  mb->setBaseWorldTransform(com);
  const btVector3 omega = v3(ang_vel);
  mb->setBaseOmega(omega);
  mb->setBaseVel(v3(lin_vel) + omega.cross(com.getOrigin() - link.getOrigin()));
  mb->updateCollisionObjectWorldTransforms(w->scratch_q, w->scratch_m);
}

void sim_robot_get_base(const SimWorld* w, SimPose* pose, double lin_vel[3], double ang_vel[3]) {
  btMultiBody* mb = w->robot;
  const btTransform com = mb->getBaseWorldTransform();
  const btTransform link = com * w->com_to_link[0];
  from_bt(link, pose);
  const btVector3 omega = mb->getBaseOmega();
  put(omega, ang_vel);
  put(mb->getBaseVel() + omega.cross(link.getOrigin() - com.getOrigin()), lin_vel);
}

void sim_robot_set_joints(SimWorld* w, const double* q, const double* qd) {
  btMultiBody* mb = w->robot;
  for (int i = 0; i < mb->getNumLinks(); ++i) {
    if (w->joint_type[i] != SIM_JOINT_REVOLUTE) continue;
    mb->setJointPos(i, q[i]);
    mb->setJointVel(i, qd[i]);
  }
  mb->updateCollisionObjectWorldTransforms(w->scratch_q, w->scratch_m);
}

void sim_robot_get_joints(const SimWorld* w, double* q, double* qd) {
  btMultiBody* mb = w->robot;
  for (int i = 0; i < mb->getNumLinks(); ++i) {
    const bool rev = w->joint_type[i] == SIM_JOINT_REVOLUTE;
    q[i] = rev ? mb->getJointPos(i) : 0.0;
    qd[i] = rev ? mb->getJointVel(i) : 0.0;
  }
}

void sim_robot_set_joint_torques(SimWorld* w, const double* tau) {
  for (int i = 0; i < w->robot->getNumLinks(); ++i) {
    w->torque[i] = w->joint_type[i] == SIM_JOINT_REVOLUTE ? tau[i] : 0.0;
  }
}

void sim_robot_add_external_force(SimWorld* w, int32_t link, const double force_world[3], const double point_world[3]) {
  btMultiBody* mb = w->robot;
  if (link < -1 || link >= mb->getNumLinks()) return;
  w->update_frames();
  const btVector3 f = v3(force_world);
  const btVector3 torque = (v3(point_world) - w->com_world[link + 1]).cross(f);
  if (link < 0) {
    mb->addBaseForce(f);
    mb->addBaseTorque(torque);
  } else {
    mb->addLinkForce(link, f);
    mb->addLinkTorque(link, torque);
  }
}

void sim_robot_add_external_torque(SimWorld* w, int32_t link, const double torque_world[3]) {
  btMultiBody* mb = w->robot;
  if (link < -1 || link >= mb->getNumLinks()) return;
  if (link < 0) {
    mb->addBaseTorque(v3(torque_world));
  } else {
    mb->addLinkTorque(link, v3(torque_world));
  }
}

void sim_robot_link_pose(const SimWorld* w, int32_t link, SimPose* pose) {
  if (link < -1 || link >= w->robot->getNumLinks()) return;
  w->update_frames();
  from_bt(w->com_frame(link) * w->com_to_link[link + 1], pose);
}

void sim_robot_momentum(const SimWorld* w, double* mass, double com[3], double com_vel[3], double lin[3], double ang[3]) {
  btMultiBody* mb = w->robot;
  const int n = mb->getNumLinks();
  w->update_frames();
  mb->compTreeLinkVelocities(w->omega_local.data(), w->vel_local.data());
  double m_total = 0;
  btVector3 mc(0, 0, 0), p(0, 0, 0), l(0, 0, 0);
  for (int k = 0; k <= n; ++k) {
    const double m = k == 0 ? mb->getBaseMass() : mb->getLinkMass(k - 1);
    const btVector3& inertia = k == 0 ? mb->getBaseInertia() : mb->getLinkInertia(k - 1);
    const btQuaternion local_to_world = w->world_to_local[k].inverse();
    const btVector3 v = quatRotate(local_to_world, w->vel_local[k]);
    const btVector3& wl = w->omega_local[k];
    const btVector3 spin = quatRotate(local_to_world, btVector3(inertia.x() * wl.x(), inertia.y() * wl.y(), inertia.z() * wl.z()));
    m_total += m;
    mc += m * w->com_world[k];
    p += m * v;
    l += w->com_world[k].cross(m * v) + spin;
  }
  *mass = m_total;
  put(mc / m_total, com);
  put(p / m_total, com_vel);
  put(p, lin);
  put(l, ang);
}

static void update_active_limits(SimWorld* w) {
  btMultiBody* mb = w->robot;
  for (size_t i = 0; i < w->limits.size(); ++i) {
    const double q = mb->getJointPos(w->limit_link[i]);
    const char near = (q - w->limit_lower[i] < w->limit_margin) || (w->limit_upper[i] - q < w->limit_margin);
    if (near && !w->limit_active[i]) w->world->addMultiBodyConstraint(w->limits[i]);
    if (!near && w->limit_active[i]) w->world->removeMultiBodyConstraint(w->limits[i]);
    w->limit_active[i] = near;
  }
}

void sim_world_step(SimWorld* w) {
  btMultiBody* mb = w->robot;
  if (mb) {
    update_active_limits(w);
    for (int i = 0; i < mb->getNumLinks(); ++i) {
      if (w->joint_type[i] == SIM_JOINT_REVOLUTE) mb->addJointTorque(i, w->torque[i]);
    }
  }
  w->world->stepSimulation(w->settings.dt, 0, w->settings.dt);
  if (mb) mb->clearForcesAndTorques();
}

int32_t sim_world_contacts(const SimWorld* w, SimContact* out, int32_t capacity) {
  int32_t count = 0;
  const double dt = w->settings.dt;
  const int manifolds = w->dispatcher->getNumManifolds();
  for (int m = 0; m < manifolds; ++m) {
    const btPersistentManifold* man = w->dispatcher->getManifoldByIndexInternal(m);
    const btMultiBodyLinkCollider* a = btMultiBodyLinkCollider::upcast(man->getBody0());
    const btMultiBodyLinkCollider* b = btMultiBodyLinkCollider::upcast(man->getBody1());
    const bool robot_is_a = a && a->m_multiBody == w->robot && !b;
    const bool robot_is_b = b && b->m_multiBody == w->robot && !a;
    if (!robot_is_a && !robot_is_b) continue;
    const btMultiBodyLinkCollider* r = robot_is_a ? a : b;
    const btCollisionObject* t = robot_is_a ? man->getBody1() : man->getBody0();
    const double sign = robot_is_a ? 1.0 : -1.0;
    for (int i = 0; i < man->getNumContacts(); ++i) {
      if (count >= capacity) return count;
      const btManifoldPoint& pt = man->getContactPoint(i);
      SimContact& c = out[count++];
      c.link = r->m_link;
      c.terrain = t->getUserIndex();
      put(robot_is_a ? pt.getPositionWorldOnA() : pt.getPositionWorldOnB(), c.position_world);
      put(sign * pt.m_normalWorldOnB, c.normal_world);
      c.distance = pt.getDistance();
      c.normal_force = pt.m_appliedImpulse / dt;
      const btVector3 fr = (pt.m_appliedImpulseLateral1 * pt.m_lateralFrictionDir1 +
                            pt.m_appliedImpulseLateral2 * pt.m_lateralFrictionDir2) * (sign / dt);
      put(fr, c.friction_force_world);
    }
  }
  return count;
}

}  // extern "C"
