#include "env/car_dynamics.h"

#include <algorithm>
#include <cmath>

#include "common/check.h"
#include "env/car_geometry.h"

namespace xgdrl::env {
namespace {

constexpr double kFrictionGain = 205000 * 0.02 * 0.02;   // 82
constexpr double kBrakeForce = 15;                       // rad/s per step
constexpr float kMotorTorque = 180 * 900 * 0.02 * 0.02;  // 64.8
constexpr float kSteerLimit = 0.4f;                      // rad
constexpr size_t kMaxParticles = 30;
constexpr size_t kMaxParticlePoints = 30;

double Sign(double v) { return v > 0 ? 1.0 : (v < 0 ? -1.0 : 0.0); }

b2PolygonShape Polygon(const std::vector<Vec2>& pts) {
  std::vector<b2Vec2> v;
  v.reserve(pts.size());
  for (const Vec2& p : pts) v.emplace_back(p.x, p.y);
  b2PolygonShape shape;
  shape.Set(v.data(), static_cast<int32>(v.size()));
  return shape;
}

}  // namespace

Car::Car(b2World* world, double x, double y, double angle) : world_(world) {
  b2BodyDef hull_def;
  hull_def.type = b2_dynamicBody;
  hull_def.position.Set(static_cast<float>(x), static_cast<float>(y));
  hull_def.angle = static_cast<float>(angle);
  hull_ = world_->CreateBody(&hull_def);
  for (const std::vector<Vec2>& poly : HullPolygons()) {
    b2PolygonShape shape = Polygon(poly);
    b2FixtureDef fd;
    fd.shape = &shape;
    fd.density = 1.0f;
    hull_->CreateFixture(&fd);
  }

  const std::vector<Vec2> wheel_poly = {{-kWheelHalfWidth, kWheelRadius},
                                        {kWheelHalfWidth, kWheelRadius},
                                        {kWheelHalfWidth, -kWheelRadius},
                                        {-kWheelHalfWidth, -kWheelRadius}};
  for (int i = 0; i < 4; ++i) {
    Wheel& w = wheels_[i];
    const Vec2 anchor = kWheelAnchors[i];
    b2BodyDef def;
    def.type = b2_dynamicBody;
    // Gymnasium places wheels at the unrotated offsets; the joints pull them
    // into place during the first step (4.2).
    def.position.Set(static_cast<float>(x + anchor.x),
                     static_cast<float>(y + anchor.y));
    def.angle = static_cast<float>(angle);
    w.tag = {BodyTag::Kind::kWheel, i};
    def.userData.pointer = reinterpret_cast<uintptr_t>(&w.tag);
    w.body = world_->CreateBody(&def);
    b2PolygonShape shape = Polygon(wheel_poly);
    b2FixtureDef fd;
    fd.shape = &shape;
    fd.density = 0.1f;
    fd.filter.categoryBits = 0x0020;
    fd.filter.maskBits = 0x001;
    fd.restitution = 0.0f;
    w.body->CreateFixture(&fd);

    b2RevoluteJointDef rjd;
    rjd.bodyA = hull_;
    rjd.bodyB = w.body;
    rjd.localAnchorA.Set(anchor.x, anchor.y);
    rjd.localAnchorB.Set(0, 0);
    rjd.enableMotor = true;
    rjd.enableLimit = true;
    rjd.maxMotorTorque = kMotorTorque;
    rjd.motorSpeed = 0;
    rjd.lowerAngle = -kSteerLimit;
    rjd.upperAngle = kSteerLimit;
    w.joint = static_cast<b2RevoluteJoint*>(world_->CreateJoint(&rjd));
  }
}

Car::~Car() {
  for (Wheel& w : wheels_) {
    world_->DestroyJoint(w.joint);
    world_->DestroyBody(w.body);
  }
  world_->DestroyBody(hull_);
}

void Car::Steer(double s) {
  wheels_[0].steer = s;
  wheels_[1].steer = s;
}

void Car::Gas(double g) {
  g = std::clamp(g, 0.0, 1.0);
  for (int i = 2; i < 4; ++i) {
    // Rises by at most 0.1 per step, drops at once.
    wheels_[i].gas += std::min(g - wheels_[i].gas, 0.1);
  }
}

void Car::Brake(double b) {
  for (Wheel& w : wheels_) w.brake = b;
}

void Car::Step(double dt) {
  for (Wheel& w : wheels_) {
    const double e = w.steer - static_cast<double>(w.joint->GetJointAngle());
    w.joint->SetMotorSpeed(
        static_cast<float>(Sign(e) * std::min(50.0 * std::abs(e), 3.0)));

    bool grass = true;
    double friction_limit = kFrictionLimit * 0.6;
    if (!w.tiles.empty()) {
      // Every tile has road_friction 1.0.
      friction_limit = std::max(friction_limit, kFrictionLimit * 1.0);
      grass = false;
    }

    const b2Vec2 forw = w.body->GetWorldVector(b2Vec2(0, 1));
    const b2Vec2 side = w.body->GetWorldVector(b2Vec2(1, 0));
    const b2Vec2 v = w.body->GetLinearVelocity();
    const double vf = double(forw.x) * v.x + double(forw.y) * v.y;
    const double vs = double(side.x) * v.x + double(side.y) * v.y;

    w.omega += dt * kEnginePower * w.gas / kWheelMomentOfInertia /
               (std::abs(w.omega) + 5.0);
    if (w.brake >= 0.9) {
      w.omega = 0;
    } else if (w.brake > 0) {
      const double dir = -Sign(w.omega);
      const double val = std::min(kBrakeForce * w.brake, std::abs(w.omega));
      w.omega += dir * val;
    }
    w.phase += w.omega * dt;

    double f_force = (-vf + w.omega * kWheelRad) * kFrictionGain;
    double p_force = -vs * kFrictionGain;
    const double force = std::sqrt(f_force * f_force + p_force * p_force);

    // Skid trails: drawing only, no effect on the physics.
    if (force > 2.0 * friction_limit) {
      const b2Vec2 pos = w.body->GetPosition();
      if (w.skid_particle && w.skid_particle->trail.grass == grass &&
          w.skid_particle->trail.points.size() < kMaxParticlePoints) {
        w.skid_particle->trail.points.push_back({pos.x, pos.y});
      } else if (!w.has_skid_start) {
        w.has_skid_start = true;
        w.skid_start = pos;
      } else {
        CreateParticle(w.skid_start, pos, grass, &w);
        w.has_skid_start = false;
      }
    } else {
      w.has_skid_start = false;
      w.skid_particle.reset();
    }

    if (force > friction_limit) {
      f_force = f_force / force * friction_limit;
      p_force = p_force / force * friction_limit;
    }
    w.omega -= dt * f_force * kWheelRad / kWheelMomentOfInertia;
    w.body->ApplyForceToCenter(
        b2Vec2(static_cast<float>(p_force * side.x + f_force * forw.x),
               static_cast<float>(p_force * side.y + f_force * forw.y)),
        true);
  }
}

void Car::CreateParticle(const b2Vec2& p1, const b2Vec2& p2, bool grass,
                         Wheel* w) {
  auto p = std::make_shared<Particle>();
  p->trail.grass = grass;
  p->trail.points = {{p1.x, p1.y}, {p2.x, p2.y}};
  particles_.push_back(p);
  // An evicted particle stays the wheel's current one (as in Gymnasium) but
  // is no longer drawn.
  while (particles_.size() > kMaxParticles) particles_.pop_front();
  w->skid_particle = std::move(p);
}

void Car::AddTile(int wheel, int tile) {
  std::vector<int>& tiles = wheels_[wheel].tiles;
  if (std::find(tiles.begin(), tiles.end(), tile) == tiles.end()) {
    tiles.push_back(tile);
  }
}

void Car::RemoveTile(int wheel, int tile) {
  std::vector<int>& tiles = wheels_[wheel].tiles;
  auto it = std::find(tiles.begin(), tiles.end(), tile);
  XG_CHECK(it != tiles.end()) << "EndContact for a tile never begun";
  tiles.erase(it);
}

void Car::FillScene(Scene* scene) const {
  const b2Vec2 p = hull_->GetPosition();
  scene->hull.position = {p.x, p.y};
  scene->hull.angle = hull_->GetAngle();
  const b2Vec2 v = hull_->GetLinearVelocity();
  scene->hull_velocity = {v.x, v.y};
  scene->hull_angular_velocity = hull_->GetAngularVelocity();
  for (int i = 0; i < 4; ++i) {
    const Wheel& w = wheels_[i];
    WheelView& view = scene->wheels[i];
    const b2Vec2 wp = w.body->GetPosition();
    view.pose.position = {wp.x, wp.y};
    view.pose.angle = w.body->GetAngle();
    view.phase = static_cast<float>(w.phase);
    view.omega = static_cast<float>(w.omega);
    view.joint_angle = w.joint->GetJointAngle();
  }
}

std::vector<SkidTrail> Car::SkidTrails() const {
  std::vector<SkidTrail> out;
  out.reserve(particles_.size());
  for (const auto& p : particles_) out.push_back(p->trail);
  return out;
}

}  // namespace xgdrl::env
