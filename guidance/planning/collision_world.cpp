#include "guidance/planning/collision_world.h"

#include <btBulletCollisionCommon.h>

#include <algorithm>
#include <cmath>
#include <optional>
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

struct AnyContact : btCollisionWorld::ContactResultCallback {
  const btCollisionObject* other = nullptr;
  btScalar addSingleResult(btManifoldPoint& cp, const btCollisionObjectWrapper* a, int, int,
                           const btCollisionObjectWrapper* b, int, int) override {
    if (cp.getDistance() < 0 && other == nullptr)
      other = a->getCollisionObject()->getUserIndex() >= 0 ? a->getCollisionObject() : b->getCollisionObject();
    return 0;
  }
};

// A box of the world in 2D plus its z range, for the prefilter.
struct BoxGeom {
  double cx = 0, cy = 0, c = 1, s = 0, hx = 0, hy = 0, zmin = 0, zmax = 0;
  double x0 = 0, x1 = 0, y0 = 0, y1 = 0;  // axis-aligned bounds of the footprint
};

BoxGeom MakeGeom(const CollisionBox& b) {
  BoxGeom g;
  g.cx = b.x, g.cy = b.y, g.c = std::cos(b.yaw), g.s = std::sin(b.yaw);
  g.hx = b.half_length, g.hy = b.half_width, g.zmin = b.z_min, g.zmax = b.z_max;
  const double ex = g.hx * std::abs(g.c) + g.hy * std::abs(g.s), ey = g.hx * std::abs(g.s) + g.hy * std::abs(g.c);
  g.x0 = g.cx - ex, g.x1 = g.cx + ex, g.y0 = g.cy - ey, g.y1 = g.cy + ey;
  return g;
}

// The foot box moving linearly from a to b, prepared once per query for the prefilter.
struct FootMotion {
  SweepPose a, b;
  double hl = 0, hw = 0, height = 0;
  bool same_yaw = true;
  double cf = 1, sf = 0;       // foot axes (same yaw)
  double ex = 0, ey = 0;       // half extents of its axis-aligned bounds around a centre
  double nx = 0, ny = 0;       // unit normal of the motion (0 when it does not move)
  double zlo = 0, zhi = 0;     // z range swept
  double x0 = 0, x1 = 0, y0 = 0, y1 = 0;  // bounds of the whole motion

  FootMotion(const SweepPose& from, const SweepPose& to, double half_length, double half_width, double h)
      : a(from), b(to), hl(half_length), hw(half_width), height(h) {
    same_yaw = a.yaw == b.yaw;
    if (same_yaw) {
      cf = std::cos(a.yaw), sf = std::sin(a.yaw);
      ex = hl * std::abs(cf) + hw * std::abs(sf);
      ey = hl * std::abs(sf) + hw * std::abs(cf);
    } else {
      ex = ey = std::hypot(hl, hw);  // a turning box stays in the disc of its half diagonal
    }
    const double dx = b.x - a.x, dy = b.y - a.y, len = std::hypot(dx, dy);
    if (len > 1e-12) nx = -dy / len, ny = dx / len;
    zlo = std::min(a.z, b.z), zhi = std::max(a.z, b.z) + height;
    x0 = std::min(a.x, b.x) - ex, x1 = std::max(a.x, b.x) + ex;
    y0 = std::min(a.y, b.y) - ey, y1 = std::max(a.y, b.y) + ey;
  }
};

// The motion stays inside the prism (hull of its footprints) x (z range). False when that prism and the
// box grown by `slack` are apart along some axis (separating axis theorem: the axes of both rectangles and
// the normal of the motion). Conservative: true may still mean no contact.
bool MayTouch(const BoxGeom& g, const FootMotion& m, double slack) {
  if (m.zhi < g.zmin - slack || m.zlo > g.zmax + slack) return false;
  if (m.x0 > g.x1 + slack || m.x1 < g.x0 - slack || m.y0 > g.y1 + slack || m.y1 < g.y0 - slack) return false;
  auto separated = [&](double nx, double ny) {  // along the unit axis n
    const double bc = g.cx * nx + g.cy * ny;
    const double rb = g.hx * std::abs(g.c * nx + g.s * ny) + g.hy * std::abs(-g.s * nx + g.c * ny);
    const double pa = m.a.x * nx + m.a.y * ny, pb = m.b.x * nx + m.b.y * ny;
    const double rf = m.same_yaw ? m.hl * std::abs(m.cf * nx + m.sf * ny) + m.hw * std::abs(-m.sf * nx + m.cf * ny) : m.ex;
    return std::min(pa, pb) - rf > bc + rb + slack || std::max(pa, pb) + rf < bc - rb - slack;
  };
  if (separated(g.c, g.s) || separated(-g.s, g.c)) return false;
  if (m.same_yaw && (separated(m.cf, m.sf) || separated(-m.sf, m.cf))) return false;
  if ((m.nx != 0 || m.ny != 0) && separated(m.nx, m.ny)) return false;
  return true;
}

// Small pools: a query holds at most one collision algorithm at a time (Bullet allocates beyond a pool),
// and the default 4096-entry pools cost more to set up than a whole planning call's queries.
btDefaultCollisionConstructionInfo SmallPools() {
  btDefaultCollisionConstructionInfo info;
  info.m_defaultMaxPersistentManifoldPoolSize = 16;
  info.m_defaultMaxCollisionAlgorithmPoolSize = 16;
  return info;
}

}  // namespace

struct CollisionWorld::Impl {
  btDefaultCollisionConfiguration config{SmallPools()};
  btCollisionDispatcher dispatcher{&config};
  btDbvtBroadphase broadphase;
  btCollisionWorld world{&dispatcher, &broadphase, &config};
  std::vector<std::unique_ptr<btBoxShape>> shapes;
  std::vector<std::unique_ptr<btCollisionObject>> objects;
  std::vector<BoxGeom> geom;  // parallel to objects
  double margin = 0.0005;
  double slack = 0.005;

  void SetMargin(btBoxShape& s, double hx, double hy, double hz) const {
    s.setMargin(static_cast<btScalar>(std::min({margin, 0.5 * hx, 0.5 * hy, 0.5 * hz})));
  }
  ~Impl() {
    for (auto& o : objects) world.removeCollisionObject(o.get());
  }
};

CollisionWorld::CollisionWorld(const std::vector<CollisionBox>& boxes, double margin, double prefilter_slack)
    : impl_(std::make_unique<Impl>()) {
  if (!(prefilter_slack >= 0.002)) throw std::invalid_argument("collision world: prefilter_slack must be >= 2 mm");
  impl_->margin = margin;
  impl_->slack = prefilter_slack;
  for (const CollisionBox& b : boxes) {
    if (!(b.half_length > 0) || !(b.half_width > 0) || !(b.z_max > b.z_min))
      throw std::invalid_argument("collision world: degenerate box");
    const double hz = 0.5 * (b.z_max - b.z_min);
    auto shape = std::make_unique<btBoxShape>(btVector3(static_cast<btScalar>(b.half_length),
                                                        static_cast<btScalar>(b.half_width), static_cast<btScalar>(hz)));
    impl_->SetMargin(*shape, b.half_length, b.half_width, hz);
    auto obj = std::make_unique<btCollisionObject>();
    obj->setCollisionShape(shape.get());
    obj->setWorldTransform(BoxTransform(b.x, b.y, 0.5 * (b.z_min + b.z_max), b.yaw));
    obj->setUserIndex(b.id);
    obj->setUserIndex2(b.part);
    impl_->world.addCollisionObject(obj.get());
    impl_->shapes.push_back(std::move(shape));
    impl_->objects.push_back(std::move(obj));
    impl_->geom.push_back(MakeGeom(b));
  }
  impl_->world.updateAabbs();
}

CollisionWorld::~CollisionWorld() = default;

size_t CollisionWorld::size() const { return impl_->objects.size(); }

SweepHit CollisionWorld::Overlap(const SweepPose& p, double half_length, double half_width, double height) const {
  SweepHit result;
  ++stats_.segments;
  std::optional<btBoxShape> shape;  // built only when some box may be touched
  btCollisionObject probe;
  AnyContact cb;
  const FootMotion m(p, p, half_length, half_width, height);
  for (size_t i = 0; i < impl_->objects.size() && cb.other == nullptr; ++i) {
    if (!MayTouch(impl_->geom[i], m, impl_->slack)) continue;
    if (!shape) {
      shape.emplace(btVector3(static_cast<btScalar>(half_length), static_cast<btScalar>(half_width),
                              static_cast<btScalar>(0.5 * height)));
      impl_->SetMargin(*shape, half_length, half_width, 0.5 * height);
      probe.setCollisionShape(&*shape);
      probe.setWorldTransform(BoxTransform(p.x, p.y, p.z + 0.5 * height, p.yaw));
      probe.setUserIndex(-1);
    }
    // What contactTest runs for every object its broad phase passes.
    ++stats_.bullet_contacts;
    impl_->world.contactPairTest(&probe, impl_->objects[i].get(), cb);
  }
  if (cb.other != nullptr) {
    result.hit = true;
    result.id = cb.other->getUserIndex();
    result.part = cb.other->getUserIndex2();
    result.fraction = 0.0;
    result.segment = 0;
  }
  return result;
}

SweepHit CollisionWorld::Cast(const SweepPose& a, const SweepPose& b, double half_length, double half_width,
                              double height) const {
  SweepHit result;
  ++stats_.segments;
  std::optional<btBoxShape> shape;
  btTransform from, to;
  btCollisionWorld::ClosestConvexResultCallback cb(btVector3(0, 0, 0), btVector3(0, 0, 0));
  const FootMotion m(a, b, half_length, half_width, height);
  for (size_t i = 0; i < impl_->objects.size(); ++i) {
    if (!MayTouch(impl_->geom[i], m, impl_->slack)) continue;
    if (!shape) {
      shape.emplace(btVector3(static_cast<btScalar>(half_length), static_cast<btScalar>(half_width),
                              static_cast<btScalar>(0.5 * height)));
      impl_->SetMargin(*shape, half_length, half_width, 0.5 * height);
      from = BoxTransform(a.x, a.y, a.z + 0.5 * height, a.yaw);
      to = BoxTransform(b.x, b.y, b.z + 0.5 * height, b.yaw);
      cb.m_convexFromWorld = from.getOrigin();
      cb.m_convexToWorld = to.getOrigin();
    }
    // What convexSweepTest runs for every object its broad phase passes (allowed penetration 0).
    ++stats_.bullet_sweeps;
    btCollisionObject* obj = impl_->objects[i].get();
    btCollisionWorld::objectQuerySingle(&*shape, from, to, obj, obj->getCollisionShape(), obj->getWorldTransform(),
                                        cb, btScalar(0));
  }
  if (cb.hasHit()) {
    result.hit = true;
    result.id = cb.m_hitCollisionObject->getUserIndex();
    result.part = cb.m_hitCollisionObject->getUserIndex2();
    result.fraction = cb.m_closestHitFraction;
    result.segment = 0;
  }
  return result;
}

SweepHit CollisionWorld::SweepSegment(const SweepPose& a, const SweepPose& b, double half_length, double half_width,
                                      double height) const {
  if (SweepHit start = Overlap(a, half_length, half_width, height); start.hit) return start;
  return Cast(a, b, half_length, half_width, height);
}

SweepHit CollisionWorld::Sweep(const std::vector<SweepPose>& path, double half_length, double half_width,
                               double height) const {
  if (path.empty()) return {};
  if (SweepHit start = Overlap(path[0], half_length, half_width, height); start.hit || path.size() == 1) return start;
  for (size_t i = 0; i + 1 < path.size(); ++i) {
    SweepHit hit = Cast(path[i], path[i + 1], half_length, half_width, height);
    if (hit.hit) {
      hit.segment = static_cast<int>(i);
      return hit;
    }
  }
  return {};
}

}  // namespace guidance
