#include "env/car_racing_sim.h"

#include <box2d/box2d.h>

#include <cmath>

#include "env/car_dynamics.h"

namespace xgdrl::env {
namespace {

constexpr int kVelocityIterations = 6 * 30;
constexpr int kPositionIterations = 2 * 30;

const BodyTag* TagOf(b2Fixture* f) {
  return reinterpret_cast<const BodyTag*>(f->GetBody()->GetUserData().pointer);
}

}  // namespace

struct CarRacingSim::Impl : public b2ContactListener {
  std::shared_ptr<const Track> track;
  // Destruction order matters: car (its bodies) before the world, and the
  // listener detached first so that teardown fires no EndContact.
  std::unique_ptr<b2World> world;
  std::unique_ptr<Car> car;
  std::vector<BodyTag> tile_tags;  // stable: bodies point into it
  std::vector<RoadQuad> road;
  std::vector<int> tile_to_quad;
  std::vector<char> visited;

  double reward = 0;          // Gymnasium's self.reward (internal total)
  double prev_reward = 0;     // self.prev_reward
  double display_reward = 0;  // self.reward when the frame is drawn
  int tile_visited_count = 0;
  bool new_lap = false;
  double t = 0;
  int steps = 0;
  double episode_return = 0;
  bool done = false;
  std::vector<Action> actions;

  Scene scene;
  std::vector<SkidTrail> skids;

  ~Impl() override { Destroy(); }

  void Destroy() {
    if (world) world->SetContactListener(nullptr);
    car.reset();
    world.reset();
  }

  void Build(std::shared_ptr<const Track> new_track) {
    Destroy();
    track = std::move(new_track);
    world = std::make_unique<b2World>(b2Vec2(0, 0));
    world->SetContactListener(this);
    const int n = track->num_tiles();
    tile_tags.assign(n, BodyTag{BodyTag::Kind::kTile, 0});
    for (int i = 0; i < n; ++i) {
      tile_tags[i].index = i;
      b2BodyDef def;  // static at the origin; vertices are world coordinates
      def.userData.pointer = reinterpret_cast<uintptr_t>(&tile_tags[i]);
      b2Body* body = world->CreateBody(&def);
      b2Vec2 v[4];
      for (int k = 0; k < 4; ++k) {
        v[k].Set(static_cast<float>(track->tiles[i].quad[k][0]),
                 static_cast<float>(track->tiles[i].quad[k][1]));
      }
      b2PolygonShape shape;
      shape.Set(v, 4);
      b2FixtureDef fd;
      fd.shape = &shape;
      fd.isSensor = true;
      fd.density = 0;
      body->CreateFixture(&fd);
    }
    road = track->RoadQuads(&tile_to_quad);
    visited.assign(n, 0);
    reward = prev_reward = display_reward = 0;
    tile_visited_count = 0;
    new_lap = false;
    t = 0;
    steps = 0;
    episode_return = 0;
    done = false;
    actions.clear();
    const TrackPoint& start = track->points.front();
    car = std::make_unique<Car>(world.get(), start.x, start.y, start.beta);
    // reset()'s step(None): physics with zero controls, no bookkeeping.
    PhysicsStep();
    display_reward = reward;
  }

  void PhysicsStep() {
    car->Step(kDt);
    world->Step(static_cast<float>(kDt), kVelocityIterations,
                kPositionIterations);
    t += kDt;
  }

  StatusOr<StepResult> Step(const Action& a) {
    if (!world) return FailedPreconditionError("Step before Reset");
    if (done) {
      return FailedPreconditionError(
          "the episode has ended; call Reset or Restore");
    }
    XG_RETURN_IF_ERROR(ValidateAction(a));
    car->Steer(-static_cast<double>(a.steer));
    car->Gas(a.gas);
    car->Brake(a.brake);
    PhysicsStep();
    display_reward = reward;  // the frame is drawn before the -0.1

    StepResult r;
    reward -= 0.1;
    r.reward = reward - prev_reward;
    prev_reward = reward;
    if (tile_visited_count == track->num_tiles() || new_lap) {
      r.terminated = true;
      r.lap_finished = true;
    }
    const b2Vec2 p = car->hull()->GetPosition();
    if (std::abs(p.x) > kPlayfield || std::abs(p.y) > kPlayfield) {
      r.terminated = true;
      r.lap_finished = false;
      r.reward = -100;
    }
    steps += 1;
    r.truncated = steps >= kMaxEpisodeSteps;
    episode_return += r.reward;
    done = r.done();
    actions.push_back(a);
    return r;
  }

  void OnContact(b2Contact* contact, bool begin) {
    const BodyTag* a = TagOf(contact->GetFixtureA());
    const BodyTag* b = TagOf(contact->GetFixtureB());
    const BodyTag* tile = nullptr;
    const BodyTag* obj = nullptr;
    if (a != nullptr && a->kind == BodyTag::Kind::kTile) {
      tile = a;
      obj = b;
    }
    if (b != nullptr && b->kind == BodyTag::Kind::kTile) {
      tile = b;
      obj = a;
    }
    if (tile == nullptr) return;
    // Any contact (hull too, begin or end) paints the tile road_color.
    road[tile_to_quad[tile->index]].color = kRoadColor;
    if (obj == nullptr || obj->kind != BodyTag::Kind::kWheel) return;
    if (!begin) {
      car->RemoveTile(obj->index, tile->index);
      return;
    }
    car->AddTile(obj->index, tile->index);
    if (visited[tile->index]) return;
    visited[tile->index] = 1;
    const int n = track->num_tiles();
    reward += 1000.0 / n;
    tile_visited_count += 1;
    // Dead in practice (tile 0 is visited at reset), kept for parity.
    if (tile->index == 0 &&
        static_cast<double>(tile_visited_count) / n > kLapCompletePercent) {
      new_lap = true;
    }
  }

  void BeginContact(b2Contact* contact) override { OnContact(contact, true); }
  void EndContact(b2Contact* contact) override { OnContact(contact, false); }
};

CarRacingSim::CarRacingSim() : impl_(std::make_unique<Impl>()) {}
CarRacingSim::~CarRacingSim() = default;
CarRacingSim::CarRacingSim(CarRacingSim&&) noexcept = default;
CarRacingSim& CarRacingSim::operator=(CarRacingSim&&) noexcept = default;

Status CarRacingSim::Reset(uint64_t seed) {
  XG_ASSIGN_OR_RETURN(Track track, GenerateTrack(seed));
  Reset(std::make_shared<const Track>(std::move(track)));
  return Status::Ok();
}

void CarRacingSim::Reset(std::shared_ptr<const Track> track) {
  XG_CHECK(track != nullptr) << "Reset with a null track";
  impl_->Build(std::move(track));
}

StatusOr<StepResult> CarRacingSim::Step(const Action& action) {
  return impl_->Step(action);
}

SimSnapshot CarRacingSim::Snapshot() const {
  return SimSnapshot{impl_->track, impl_->actions};
}

Status CarRacingSim::Restore(const SimSnapshot& snapshot) {
  if (snapshot.track == nullptr) {
    return InvalidArgumentError("snapshot has no track");
  }
  const std::vector<Action>& mine = impl_->actions;
  const std::vector<Action>& want = snapshot.actions;
  bool is_prefix = impl_->world != nullptr && impl_->track == snapshot.track &&
                   mine.size() <= want.size();
  for (size_t i = 0; is_prefix && i < mine.size(); ++i) {
    is_prefix = mine[i] == want[i];
  }
  size_t from = mine.size();
  if (!is_prefix) {
    impl_->Build(snapshot.track);
    from = 0;
  }
  for (size_t i = from; i < want.size(); ++i) {
    StatusOr<StepResult> r = impl_->Step(want[i]);
    if (!r.ok()) {
      return InvalidArgumentError(
          "snapshot action " + std::to_string(i) +
          " cannot be replayed: " + r.status().ToString());
    }
  }
  return Status::Ok();
}

const Scene& CarRacingSim::scene() {
  Impl& m = *impl_;
  XG_CHECK(m.world != nullptr) << "scene() before Reset";
  m.scene.road = &m.road;
  m.car->FillScene(&m.scene);
  m.skids = m.car->SkidTrails();
  m.scene.skids = &m.skids;
  m.scene.t = m.t;
  m.scene.total_reward = m.display_reward;
  return m.scene;
}

bool CarRacingSim::has_episode() const { return impl_->world != nullptr; }
const Track& CarRacingSim::track() const {
  XG_CHECK(impl_->track != nullptr) << "track() before Reset";
  return *impl_->track;
}
std::shared_ptr<const Track> CarRacingSim::shared_track() const {
  return impl_->track;
}
double CarRacingSim::hull_x() const {
  return impl_->car->hull()->GetPosition().x;
}
double CarRacingSim::hull_y() const {
  return impl_->car->hull()->GetPosition().y;
}
double CarRacingSim::hull_angle() const {
  return impl_->car->hull()->GetAngle();
}
double CarRacingSim::speed() const {
  return impl_->car->hull()->GetLinearVelocity().Length();
}
int CarRacingSim::tiles_visited() const { return impl_->tile_visited_count; }
bool CarRacingSim::tile_visited(int index) const {
  XG_CHECK(index >= 0 && index < tiles_total()) << "tile " << index;
  return impl_->visited[index] != 0;
}
int CarRacingSim::tiles_total() const {
  return impl_->track ? impl_->track->num_tiles() : 0;
}
int CarRacingSim::steps() const { return impl_->steps; }
double CarRacingSim::t() const { return impl_->t; }
double CarRacingSim::total_reward() const { return impl_->episode_return; }
bool CarRacingSim::done() const { return impl_->done; }
std::vector<int> CarRacingSim::wheel_tiles(int w) const {
  XG_CHECK(w >= 0 && w < 4) << "wheel " << w;
  return impl_->car->wheel_tiles(w);
}

}  // namespace xgdrl::env
