// The CarRacing car (car_racing.md 4): a hull and four wheels on Box2D with
// Gymnasium's top-down tyre model.
//
// INTERNAL to the simulator: this header includes Box2D and is used only by
// car_racing_sim.cc. Public code sees the car through CarRacingSim / Scene.
//
// The Car owns its five bodies and four joints inside a b2World that the
// caller owns and that must outlive it. Not thread-safe.
#ifndef XGDRL_ENV_CAR_DYNAMICS_H_
#define XGDRL_ENV_CAR_DYNAMICS_H_

#include <box2d/box2d.h>

#include <array>
#include <deque>
#include <memory>
#include <vector>

#include "env/scene.h"

namespace xgdrl::env {

// Box2D body user data tags: what a body is, for the contact listener.
struct BodyTag {
  enum class Kind { kTile, kWheel };
  Kind kind;
  int index;  // tile index or wheel index (0 FL, 1 FR, 2 RL, 3 RR)
};

inline constexpr double kEnginePower = 100000000 * 0.02 * 0.02;      // 40000
inline constexpr double kWheelMomentOfInertia = 4000 * 0.02 * 0.02;  // 1.6
inline constexpr double kFrictionLimit = 1000000 * 0.02 * 0.02;      // 400
inline constexpr double kWheelRad = 27 * 0.02;                       // 0.54

class Car {
 public:
  // Creates the hull at (x, y) with heading angle (rad) and the wheels at
  // the unrotated anchor offsets, as Gymnasium does (4.2).
  Car(b2World* world, double x, double y, double angle);
  ~Car();
  Car(const Car&) = delete;
  Car& operator=(const Car&) = delete;

  // Controls (4.3). steer > 0 turns left (the env passes -action.steer).
  void Steer(double s);
  void Gas(double g);
  void Brake(double b);

  // The tyre model for one time step of dt seconds (4.4); call before
  // b2World::Step.
  void Step(double dt);

  // Contact bookkeeping from the listener: wheel `wheel` starts/stops
  // touching tile `tile`.
  void AddTile(int wheel, int tile);
  void RemoveTile(int wheel, int tile);
  const std::vector<int>& wheel_tiles(int wheel) const {
    return wheels_[wheel].tiles;
  }

  const b2Body* hull() const { return hull_; }
  void FillScene(Scene* scene) const;
  // Skid trails in creation order (at most 30).
  std::vector<SkidTrail> SkidTrails() const;

 private:
  struct Particle {
    SkidTrail trail;
  };
  struct Wheel {
    b2Body* body = nullptr;
    b2RevoluteJoint* joint = nullptr;
    BodyTag tag;
    double gas = 0;
    double brake = 0;
    double steer = 0;
    double phase = 0;
    double omega = 0;
    std::vector<int> tiles;  // tile indices being touched (a set)
    bool has_skid_start = false;
    b2Vec2 skid_start;
    std::shared_ptr<Particle> skid_particle;
  };

  void CreateParticle(const b2Vec2& p1, const b2Vec2& p2, bool grass, Wheel* w);

  b2World* world_;
  b2Body* hull_ = nullptr;
  std::array<Wheel, 4> wheels_;
  std::deque<std::shared_ptr<Particle>> particles_;
};

}  // namespace xgdrl::env

#endif  // XGDRL_ENV_CAR_DYNAMICS_H_
