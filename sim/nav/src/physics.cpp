#include "datnav/nav/physics.h"

#include <BulletCollision/NarrowPhaseCollision/btRaycastCallback.h>
#include <btBulletCollisionCommon.h>
#include <btBulletDynamicsCommon.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <mutex>
#include <unordered_map>

#include "datnav/base/hash.h"

namespace datnav {
namespace {

btVector3 bt(const Eigen::Vector3f& v) { return {v.x(), v.y(), v.z()}; }
Eigen::Vector3f eig(const btVector3& v) { return {float(v.x()), float(v.y()), float(v.z())}; }

// Whether any contact penetrates; once one does, the other objects are
// skipped (the answer cannot change).
struct PenetrationCallback : btCollisionWorld::ContactResultCallback {
  bool touching = false;
  bool needsCollision(btBroadphaseProxy* proxy) const override {
    return !touching && btCollisionWorld::ContactResultCallback::needsCollision(proxy);
  }
  btScalar addSingleResult(btManifoldPoint& point, const btCollisionObjectWrapper*, int, int,
                           const btCollisionObjectWrapper*, int, int) override {
    if (point.getDistance() < 0) touching = true;
    return 0;
  }
};

// Whether a sweep hits anything at all: the first hit sets the closest
// fraction to 0, at which Bullet stops visiting further objects. Bullet
// reports a first hit exactly when its closest-hit callback would report
// one, so the answer is the same, without searching the rest for a closer one.
struct AnyConvexHit : btCollisionWorld::ConvexResultCallback {
  btScalar addSingleResult(btCollisionWorld::LocalConvexResult&, bool) override {
    m_closestHitFraction = 0;
    return 0;
  }
};

// A capsule sweep's end points, bit for bit.
using SweepKey = std::array<std::uint32_t, 6>;
struct SweepKeyHash {
  std::size_t operator()(const SweepKey& k) const { return std::size_t(fnv1a64_words(k)); }
};
SweepKey sweep_key(const Eigen::Vector3f& from, const Eigen::Vector3f& to) {
  SweepKey k;
  std::memcpy(k.data(), from.data(), 3 * sizeof(float));
  std::memcpy(k.data() + 3, to.data(), 3 * sizeof(float));
  return k;
}

}  // namespace

struct PhysicsWorld::Impl {
  AgentBody body;
  btDefaultCollisionConfiguration configuration;
  btCollisionDispatcher dispatcher{&configuration};
  btDbvtBroadphase broadphase;
  btSequentialImpulseConstraintSolver solver;
  btDiscreteDynamicsWorld world{&dispatcher, &broadphase, &solver, &configuration};
  std::vector<std::unique_ptr<btTriangleMesh>> meshes;
  std::vector<std::unique_ptr<btCollisionShape>> shapes;
  std::vector<std::unique_ptr<btDefaultMotionState>> motion_states;
  std::vector<std::unique_ptr<btRigidBody>> bodies;
  // Per scene object: its body, and the offset from body frame to model frame.
  std::vector<btRigidBody*> object_body;
  std::vector<Eigen::Affine3f> body_to_object;
  std::unique_ptr<btCapsuleShape> capsule;
  btCollisionObject capsule_object;
  float capsule_centre_height = 0;  // above the floor point, m
  Eigen::AlignedBox3f bounds;
  // Sweep results already computed (the same grid moves are tested by
  // survey_floor() and again by NavGraph::build(), and by every episode's
  // MoveAhead); cleared when simulate() moves the dynamic objects.
  std::mutex sweeps_mutex;
  std::unordered_map<SweepKey, bool, SweepKeyHash> sweeps;
  // Bullet's queries are not safe to run at once on one collision world (its
  // broadphase keeps one ray-test stack, and the capsule object is moved for
  // contact tests): environments sharing one World take turns here.
  std::mutex query_mutex;
  static constexpr std::size_t kMaxSweeps = 1 << 18;  // then it starts again

  ~Impl() {
    for (auto& b : bodies) world.removeRigidBody(b.get());
  }

  btRigidBody* add_body(std::unique_ptr<btCollisionShape> shape, const btTransform& start,
                        float mass, int user_index) {
    btVector3 inertia(0, 0, 0);
    if (mass > 0) shape->calculateLocalInertia(mass, inertia);
    auto state = std::make_unique<btDefaultMotionState>(start);
    btRigidBody::btRigidBodyConstructionInfo info(mass, state.get(), shape.get(), inertia);
    info.m_friction = 0.8f;
    info.m_restitution = 0.0f;
    auto body_ptr = std::make_unique<btRigidBody>(info);
    body_ptr->setUserIndex(user_index);
    world.addRigidBody(body_ptr.get());
    btRigidBody* raw = body_ptr.get();
    shapes.push_back(std::move(shape));
    motion_states.push_back(std::move(state));
    bodies.push_back(std::move(body_ptr));
    return raw;
  }

  // Static triangle mesh of a model placed in the world (vertices baked in world frame).
  bool add_static(const Model& model, const Eigen::Affine3f& transform, int user_index) {
    auto mesh = std::make_unique<btTriangleMesh>(true, false);
    for (const auto& part : model.parts) {
      for (std::size_t i = 0; i + 2 < part.indices.size(); i += 3) {
        const Eigen::Vector3f a = transform * part.positions[part.indices[i]];
        const Eigen::Vector3f b = transform * part.positions[part.indices[i + 1]];
        const Eigen::Vector3f c = transform * part.positions[part.indices[i + 2]];
        if ((b - a).cross(c - a).squaredNorm() < 1e-16f) continue;  // degenerate
        mesh->addTriangle(bt(a), bt(b), bt(c), false);
        bounds.extend(a);
        bounds.extend(b);
        bounds.extend(c);
      }
    }
    if (mesh->getNumTriangles() == 0) return false;
    auto shape = std::make_unique<btBvhTriangleMeshShape>(mesh.get(), true, true);
    meshes.push_back(std::move(mesh));
    add_body(std::move(shape), btTransform::getIdentity(), 0, user_index);
    return true;
  }
};

PhysicsWorld::PhysicsWorld(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
PhysicsWorld::PhysicsWorld(PhysicsWorld&&) noexcept = default;
PhysicsWorld& PhysicsWorld::operator=(PhysicsWorld&&) noexcept = default;
PhysicsWorld::~PhysicsWorld() = default;

Expected<PhysicsWorld> PhysicsWorld::build(const Scene& scene, const AgentBody& body,
                                           const PhysicsConfig& config) {
  auto impl = std::make_unique<Impl>();
  impl->body = body;
  impl->world.setGravity(btVector3(0, -9.81f, 0));
  for (std::size_t i = 0; i < scene.architecture.size(); ++i) {
    const auto& piece = scene.architecture[i];
    if (!impl->add_static(scene.models[piece.model], piece.transform, -1)) {
      return make_error(scene.source,
                        "architecture[" + std::to_string(i) + "] has no non-degenerate triangles");
    }
  }
  impl->object_body.assign(scene.objects.size(), nullptr);
  impl->body_to_object.assign(scene.objects.size(), Eigen::Affine3f::Identity());
  for (std::size_t i = 0; i < scene.objects.size(); ++i) {
    const SceneObject& object = scene.objects[i];
    const Model& model = scene.models[object.model];
    const int index = static_cast<int>(i);
    if (object.is_static) {
      if (!impl->add_static(model, object.transform, index)) {
        return make_error(scene.source,
                          "object \"" + object.id + "\" has no non-degenerate triangles");
      }
      impl->object_body[i] = impl->bodies.back().get();
      impl->body_to_object[i] = object.transform;  // vertices are baked in the world frame
      continue;
    }
    // Convex hull in a frame centred on the placed object's bounds (rigid body
    // transforms cannot carry the object's scale, so it is baked into the points).
    const Eigen::Vector3f centre = object.world_bounds.center();
    auto hull = std::make_unique<btConvexHullShape>();
    for (const auto& part : model.parts) {
      for (const auto& p : part.positions) hull->addPoint(bt(object.transform * p - centre), false);
    }
    hull->recalcLocalAabb();
    hull->optimizeConvexHull();
    hull->setMargin(config.hull_margin);
    const Eigen::Vector3f size = object.world_bounds.sizes();
    const float mass =
        std::max(config.min_dynamic_mass, 0.5f * size.prod() * config.dynamic_density);
    btTransform start = btTransform::getIdentity();
    start.setOrigin(bt(centre));
    impl->object_body[i] = impl->add_body(std::move(hull), start, mass, index);
    impl->body_to_object[i] = Eigen::Translation3f(-centre) * object.transform;
    impl->bounds.extend(object.world_bounds);
  }
  const float total = body.height - body.step_height;
  impl->capsule = std::make_unique<btCapsuleShape>(body.radius, total - 2 * body.radius);
  impl->capsule_object.setCollisionShape(impl->capsule.get());
  impl->capsule_centre_height = body.step_height + total / 2;
  impl->world.updateAabbs();
  impl->world.getCollisionWorld()->performDiscreteCollisionDetection();
  return PhysicsWorld(std::move(impl));
}

const AgentBody& PhysicsWorld::body() const { return impl_->body; }
Eigen::AlignedBox3f PhysicsWorld::bounds() const { return impl_->bounds; }

bool PhysicsWorld::capsule_fits(const Eigen::Vector3f& floor) const {
  btTransform t = btTransform::getIdentity();
  t.setOrigin(bt(floor + Eigen::Vector3f(0, impl_->capsule_centre_height, 0)));
  PenetrationCallback callback;
  std::lock_guard<std::mutex> lock(impl_->query_mutex);
  impl_->capsule_object.setWorldTransform(t);
  impl_->world.contactTest(&impl_->capsule_object, callback);
  return !callback.touching;
}

bool PhysicsWorld::capsule_sweep_free(const Eigen::Vector3f& from,
                                      const Eigen::Vector3f& to) const {
  const SweepKey key = sweep_key(from, to);
  {
    std::lock_guard<std::mutex> lock(impl_->sweeps_mutex);
    if (const auto it = impl_->sweeps.find(key); it != impl_->sweeps.end()) return it->second;
  }
  const Eigen::Vector3f lift(0, impl_->capsule_centre_height, 0);
  btTransform a = btTransform::getIdentity();
  btTransform b = btTransform::getIdentity();
  a.setOrigin(bt(from + lift));
  b.setOrigin(bt(to + lift));
  AnyConvexHit callback;
  {
    std::lock_guard<std::mutex> lock(impl_->query_mutex);
    impl_->world.convexSweepTest(impl_->capsule.get(), a, b, callback, 0);
  }
  const bool free = !callback.hasHit();
  std::lock_guard<std::mutex> lock(impl_->sweeps_mutex);
  if (impl_->sweeps.size() >= Impl::kMaxSweeps) impl_->sweeps.clear();
  impl_->sweeps.emplace(key, free);
  return free;
}

std::optional<RayHit> PhysicsWorld::ray_cast(const Eigen::Vector3f& from,
                                             const Eigen::Vector3f& to) const {
  btCollisionWorld::ClosestRayResultCallback callback(bt(from), bt(to));
  callback.m_flags |= btTriangleRaycastCallback::kF_KeepUnflippedNormal;
  {
    std::lock_guard<std::mutex> lock(impl_->query_mutex);
    impl_->world.rayTest(bt(from), bt(to), callback);
  }
  if (!callback.hasHit()) return std::nullopt;
  RayHit hit;
  hit.fraction = float(callback.m_closestHitFraction);
  hit.point = eig(callback.m_hitPointWorld);
  hit.normal = eig(callback.m_hitNormalWorld);
  hit.object = callback.m_collisionObject->getUserIndex();
  return hit;
}

std::vector<RayHit> PhysicsWorld::ray_cast_all(const Eigen::Vector3f& from,
                                               const Eigen::Vector3f& to) const {
  btCollisionWorld::AllHitsRayResultCallback callback(bt(from), bt(to));
  callback.m_flags |= btTriangleRaycastCallback::kF_KeepUnflippedNormal;
  {
    std::lock_guard<std::mutex> lock(impl_->query_mutex);
    impl_->world.rayTest(bt(from), bt(to), callback);
  }
  std::vector<RayHit> hits;
  for (int i = 0; i < callback.m_hitFractions.size(); ++i) {
    RayHit hit;
    hit.fraction = float(callback.m_hitFractions[i]);
    hit.point = eig(callback.m_hitPointWorld[i]);
    hit.normal = eig(callback.m_hitNormalWorld[i]);
    hit.object = callback.m_collisionObjects[i]->getUserIndex();
    hits.push_back(hit);
  }
  std::sort(hits.begin(), hits.end(),
            [](const RayHit& a, const RayHit& b) { return a.fraction < b.fraction; });
  return hits;
}

void PhysicsWorld::simulate(float seconds, float time_step) {
  {
    std::lock_guard<std::mutex> lock(impl_->sweeps_mutex);
    impl_->sweeps.clear();
  }
  const int steps = std::max(1, static_cast<int>(std::lround(seconds / time_step)));
  std::lock_guard<std::mutex> lock(impl_->query_mutex);
  for (int i = 0; i < steps; ++i) impl_->world.stepSimulation(time_step, 0, time_step);
}

Eigen::Affine3f PhysicsWorld::object_transform(int object) const {
  const btRigidBody* body = impl_->object_body[object];
  const btTransform& t = body->getWorldTransform();
  Eigen::Affine3f body_pose = Eigen::Affine3f::Identity();
  const btMatrix3x3& r = t.getBasis();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) body_pose.linear()(i, j) = float(r[i][j]);
  }
  body_pose.translation() = eig(t.getOrigin());
  return body_pose * impl_->body_to_object[object];
}

float PhysicsWorld::max_dynamic_speed() const {
  float speed = 0;
  for (const auto& body : impl_->bodies) {
    if (body->getInvMass() > 0) speed = std::max(speed, float(body->getLinearVelocity().length()));
  }
  return speed;
}

int PhysicsWorld::count_penetrations(float depth) const {
  std::lock_guard<std::mutex> lock(impl_->query_mutex);
  impl_->world.getCollisionWorld()->performDiscreteCollisionDetection();
  int count = 0;
  btDispatcher* dispatcher = impl_->world.getDispatcher();
  for (int m = 0; m < dispatcher->getNumManifolds(); ++m) {
    const btPersistentManifold* manifold = dispatcher->getManifoldByIndexInternal(m);
    for (int p = 0; p < manifold->getNumContacts(); ++p) {
      if (manifold->getContactPoint(p).getDistance() < -depth) ++count;
    }
  }
  return count;
}

}  // namespace datnav
