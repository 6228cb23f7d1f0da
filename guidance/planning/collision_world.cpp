#include "guidance/planning/collision_world.h"

#include <btBulletCollisionCommon.h>

#include <algorithm>
#include <stdexcept>

namespace guidance {
namespace {

btTransform BoxTransform(double x, double y, double z_centre, double yaw) {
  btTransform T;
  T.setIdentity();
  T.setOrigin(btVector3(static_cast<btScalar>(x), static_cast<btScalar>(y), static_cast<btScalar>(z_centre)));
  btQuaternion q;
  q.setRotation(btVector3(0, 0, 1), static_cast<btScalar>(yaw));
  T.setRotation(q);
  return T;
}

struct FirstHit : btCollisionWorld::ClosestConvexResultCallback {
  FirstHit() : ClosestConvexResultCallback(btVector3(0, 0, 0), btVector3(0, 0, 0)) {}
};

struct AnyContact : btCollisionWorld::ContactResultCallback {
  const btCollisionObject* other = nullptr;
  btScalar addSingleResult(btManifoldPoint& cp, const btCollisionObjectWrapper* a, int, int,
                           const btCollisionObjectWrapper* b, int, int) override {
    if (cp.getDistance() < 0 && other == nullptr) other = a->getCollisionObject()->getUserIndex() >= 0 ? a->getCollisionObject() : b->getCollisionObject();
    return 0;
  }
};

}  // namespace

struct CollisionWorld::Impl {
  btDefaultCollisionConfiguration config;
  btCollisionDispatcher dispatcher{&config};
  btDbvtBroadphase broadphase;
  btCollisionWorld world{&dispatcher, &broadphase, &config};
  std::vector<std::unique_ptr<btBoxShape>> shapes;
  std::vector<std::unique_ptr<btCollisionObject>> objects;
  double margin = 0.0005;

  std::unique_ptr<btBoxShape> MakeBox(double hx, double hy, double hz) const {
    auto s = std::make_unique<btBoxShape>(btVector3(static_cast<btScalar>(hx), static_cast<btScalar>(hy),
                                                    static_cast<btScalar>(hz)));
    s->setMargin(static_cast<btScalar>(std::min({margin, 0.5 * hx, 0.5 * hy, 0.5 * hz})));
    return s;
  }
  ~Impl() {
    for (auto& o : objects) world.removeCollisionObject(o.get());
  }
};

CollisionWorld::CollisionWorld(const std::vector<CollisionBox>& boxes, double margin) : impl_(std::make_unique<Impl>()) {
  impl_->margin = margin;
  for (const CollisionBox& b : boxes) {
    if (!(b.half_length > 0) || !(b.half_width > 0) || !(b.z_max > b.z_min))
      throw std::invalid_argument("collision world: degenerate box");
    auto shape = impl_->MakeBox(b.half_length, b.half_width, 0.5 * (b.z_max - b.z_min));
    auto obj = std::make_unique<btCollisionObject>();
    obj->setCollisionShape(shape.get());
    obj->setWorldTransform(BoxTransform(b.x, b.y, 0.5 * (b.z_min + b.z_max), b.yaw));
    obj->setUserIndex(b.id);
    obj->setUserIndex2(b.part);
    impl_->world.addCollisionObject(obj.get());
    impl_->shapes.push_back(std::move(shape));
    impl_->objects.push_back(std::move(obj));
  }
  impl_->world.updateAabbs();
}

CollisionWorld::~CollisionWorld() = default;

size_t CollisionWorld::size() const { return impl_->objects.size(); }

SweepHit CollisionWorld::Sweep(const std::vector<SweepPose>& path, double half_length, double half_width,
                               double height) const {
  SweepHit result;
  if (path.size() < 2 || impl_->objects.empty()) return path.size() == 1 ? Overlap(path[0], half_length, half_width, height) : result;
  // A convex cast that starts in contact may report nothing: test the start pose discretely first.
  if (SweepHit start = Overlap(path[0], half_length, half_width, height); start.hit) return start;
  const auto shape = impl_->MakeBox(half_length, half_width, 0.5 * height);
  for (size_t i = 0; i + 1 < path.size(); ++i) {
    const SweepPose& a = path[i];
    const SweepPose& b = path[i + 1];
    FirstHit cb;
    impl_->world.convexSweepTest(shape.get(), BoxTransform(a.x, a.y, a.z + 0.5 * height, a.yaw),
                                 BoxTransform(b.x, b.y, b.z + 0.5 * height, b.yaw), cb);
    if (cb.hasHit()) {
      result.hit = true;
      result.id = cb.m_hitCollisionObject->getUserIndex();
      result.part = cb.m_hitCollisionObject->getUserIndex2();
      result.fraction = cb.m_closestHitFraction;
      result.segment = static_cast<int>(i);
      return result;
    }
  }
  return result;
}

SweepHit CollisionWorld::Overlap(const SweepPose& p, double half_length, double half_width, double height) const {
  SweepHit result;
  if (impl_->objects.empty()) return result;
  const auto shape = impl_->MakeBox(half_length, half_width, 0.5 * height);
  btCollisionObject probe;
  probe.setCollisionShape(shape.get());
  probe.setWorldTransform(BoxTransform(p.x, p.y, p.z + 0.5 * height, p.yaw));
  probe.setUserIndex(-1);
  AnyContact cb;
  impl_->world.contactTest(&probe, cb);
  if (cb.other != nullptr) {
    result.hit = true;
    result.id = cb.other->getUserIndex();
    result.part = cb.other->getUserIndex2();
    result.fraction = 0.0;
    result.segment = 0;
  }
  return result;
}

}  // namespace guidance
