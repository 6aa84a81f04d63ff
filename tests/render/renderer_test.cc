#include "env/render/renderer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "env/render/canvas.h"
#include "env/render/smoothscale.h"
#include "env/render/synthetic_scene.h"

namespace xgdrl::env {

// Readable failure messages for colours (found by ADL).
inline void PrintTo(const Rgb& c, std::ostream* os) {
  *os << "(" << int(c.r) << "," << int(c.g) << "," << int(c.b) << ")";
}

namespace {

using Image = std::vector<uint8_t>;

Rgb At(const Image& img, int col, int row, int width = kStateWidth) {
  EXPECT_TRUE(col >= 0 && col < width && row >= 0 &&
              (row + 1) * width * 3 <= static_cast<int>(img.size()))
      << "pixel " << col << "," << row << " outside the image";
  if (col < 0 || col >= width || row < 0 ||
      (row + 1) * width * 3 > static_cast<int>(img.size())) {
    return {1, 2, 3};
  }
  const uint8_t* p = &img[(row * width + col) * 3];
  return {p[0], p[1], p[2]};
}

std::unique_ptr<SceneRenderer> MakeRenderer(
    bool offset = true, const std::string& backend = "osmesa") {
  RenderOptions options;
  options.smoothscale_offset = offset;
  options.state_backend = backend;
  options.human_backend = backend;
  auto renderer = SceneRenderer::Create(options);
  EXPECT_TRUE(renderer.ok()) << renderer.status();
  return std::move(renderer).value();
}

Image State(SceneRenderer* r, const Scene& scene) {
  Image img(kStateBytes);
  r->RenderState(scene, img.data());
  return img;
}

// The state-pixel position of world point p (car_racing.md 6.1 + 6.6),
// derived independently of the renderer's matrices.
Vec2 StatePixel(const Scene& s, Vec2 p) {
  const double zoom = 0.6 * std::max(1 - s.t, 0.0) + 16.2 * std::min(s.t, 1.0);
  const double a = -s.hull.angle;
  const double dx = p.x - s.hull.position.x, dy = p.y - s.hull.position.y;
  const double rx = std::cos(a) * dx - std::sin(a) * dy;
  const double ry = std::sin(a) * dx + std::cos(a) * dy;
  return {static_cast<float>((500 + zoom * rx) * 96 / 1000),
          static_cast<float>((600 - zoom * ry) * 96 / 800)};
}

constexpr Rgb kBlackPx{0, 0, 0};

bool IsHullRed(Rgb c) { return c.r > 150 && c.g < 40 && c.b < 40; }

// A straight road along +y through the origin, 40 tiles from y = -70.
const SyntheticRoad& StraightRoad() {
  static const SyntheticRoad road =
      MakeRoad({0, -70}, 0.0, std::vector<double>(40, 0.0));
  return road;
}

const SyntheticRoad& LoopRoad() {
  static const SyntheticRoad road = MakeLoopRoad(150.0, 30);
  return road;
}

TEST(RendererTest, UnknownBackendIsAnError) {
  RenderOptions state;
  state.state_backend = "nope";
  EXPECT_EQ(SceneRenderer::Create(state).status().code(),
            StatusCode::kInvalidArgument);
  RenderOptions human;  // refused at Create, not at the first RenderHuman
  human.human_backend = "nope";
  EXPECT_EQ(SceneRenderer::Create(human).status().code(),
            StatusCode::kInvalidArgument);
}

// The renderer's behaviour on every state backend.
class RendererBackendTest : public ::testing::TestWithParam<std::string> {
 protected:
  std::unique_ptr<SceneRenderer> MakeRenderer(bool offset = true) {
    return ::xgdrl::env::MakeRenderer(offset, GetParam());
  }
};

TEST_P(RendererBackendTest, CarIsCentredAtColumn48Row72FacingUp) {
  auto r = MakeRenderer();
  for (float angle : {0.0f, 1.0f, 2.5f, -2.0f}) {
    // A white marker 10 units ahead of the car and a blue one 5.5 behind.
    const Vec2 pos{12, 30};
    const Vec2 fwd{-std::sin(angle), std::cos(angle)};
    auto marker = [&](float d, Rgb color) {
      RoadQuad q;
      const Vec2 c{pos.x + d * fwd.x, pos.y + d * fwd.y};
      q.pts = {{{c.x - 1.5f, c.y - 1.5f},
                {c.x + 1.5f, c.y - 1.5f},
                {c.x + 1.5f, c.y + 1.5f},
                {c.x - 1.5f, c.y + 1.5f}}};
      q.color = color;
      return q;
    };
    const std::vector<RoadQuad> road = {marker(10, {255, 255, 255}),
                                        marker(-5.5f, {0, 0, 255})};
    const Scene scene = MakeCarScene(&road, {pos, angle}, 2.0);
    const Image img = State(r.get(), scene);
    EXPECT_TRUE(IsHullRed(At(img, 48, 72))) << "angle " << angle;
    EXPECT_TRUE(IsHullRed(At(img, 48, 71))) << "angle " << angle;
    // Ahead is up: 10 units * 1.944 px/unit above row 72.
    EXPECT_EQ(At(img, 48, 72 - 19), (Rgb{253, 253, 253})) << "angle " << angle;
    EXPECT_EQ(At(img, 48, 72 + 16), (Rgb{0, 0, 0}))
        << "bar row, angle " << angle;
    EXPECT_EQ(At(img, 48, 72 + 10), (Rgb{0, 0, 253})) << "angle " << angle;
    // The hull is ~3.7 px wide: columns 45 and 51 are no longer red.
    EXPECT_FALSE(IsHullRed(At(img, 45, 72)));
    EXPECT_FALSE(IsHullRed(At(img, 51, 72)));
  }
}

TEST_P(RendererBackendTest, FlatColoursCarryTheSmoothscaleOffset) {
  const Scene scene = MakeCarScene(&StraightRoad().quads, {{25, 25}, 0}, 2.0);
  for (bool offset : {true, false}) {
    auto r = MakeRenderer(offset);
    const Image img = State(r.get(), scene);
    const int d = offset ? 2 : 0;
    // Grass cell [33.3, 50]^2 (both lattice indices even), bg at x = 25.
    const Vec2 grass = StatePixel(scene, {41.7f, 41.7f});
    const Vec2 bg = StatePixel(scene, {25, 45});
    EXPECT_EQ(At(img, grass.x, grass.y),
              (Rgb{uint8_t(102 - d), uint8_t(230 - d), uint8_t(102 - d)}));
    EXPECT_EQ(At(img, bg.x, bg.y),
              (Rgb{uint8_t(102 - d), uint8_t(204 - d), uint8_t(102 - d)}));
    // The road (x in [-6.67, 6.67]): tile centres of the three shades.
    for (int i = 28; i < 31; ++i) {  // y = 29.75 .. 36.75
      const Vec2 c = StraightRoad().centre[i].position;
      const Vec2 px = StatePixel(scene, c);
      const uint8_t v = static_cast<uint8_t>(102 + 0.01 * (i % 3) * 255 - d);
      EXPECT_EQ(At(img, px.x, px.y), (Rgb{v, v, v})) << "tile " << i;
    }
  }
}

TEST_P(RendererBackendTest, BarRowsAreBlackExceptIndicatorsAndScore) {
  auto r = MakeRenderer();
  Scene scene = MakeCarScene(&StraightRoad().quads, {{0, 0}, 0}, 2.0);
  const Image img = State(r.get(), scene);
  int score_pixels = 0;
  for (int row = 84; row < 96; ++row) {
    for (int col = 0; col < 96; ++col) {
      const Rgb c = At(img, col, row);
      if (col < 12 && row >= 87 && row <= 92) {
        score_pixels += c.r > 60;  // "0000"
        EXPECT_TRUE(c.r == c.g && c.g == c.b) << col << "," << row;
      } else {
        ASSERT_EQ(c, (Rgb{0, 0, 0})) << "col " << col << " row " << row;
      }
    }
  }
  EXPECT_GT(score_pixels, 10);
  // Row 83 is scene (the road), not bar.
  EXPECT_FALSE(At(img, 48, 83) == kBlackPx);
}

// Sum of one channel over a rectangle of the bar.
int Sum(const Image& img, int c0, int c1, int r0, int r1, int channel) {
  int s = 0;
  for (int row = r0; row < r1; ++row) {
    for (int col = c0; col < c1; ++col)
      s += img[(row * 96 + col) * 3 + channel];
  }
  return s;
}

TEST_P(RendererBackendTest, IndicatorsFollowSpeedSteeringAbsAndGyro) {
  auto r = MakeRenderer();
  Scene scene = MakeCarScene(&StraightRoad().quads, {{0, 0}, 0}, 2.0);
  // Speed bar: x 125-150 of 1000 -> columns 12-14, grows up from row 93.6.
  int last = -1;
  for (float speed : {0.0f, 20.0f, 50.0f, 80.0f}) {
    scene.hull_velocity = {speed * 0.6f, speed * 0.8f};
    const int s = Sum(State(r.get(), scene), 12, 15, 84, 96, 1);
    EXPECT_GT(s, last) << "speed " << speed;
    last = s;
  }
  scene.hull_velocity = {0, 0};
  // Steering: wheel 0's joint angle, a green bar from column 48 to the left
  // for a positive angle (width -250*angle of 1000 px), to the right for a
  // negative one.
  scene.wheels[0].joint_angle = 0.2f;
  Image img = State(r.get(), scene);
  EXPECT_GT(Sum(img, 43, 48, 86, 92, 1), 20 * 200);
  EXPECT_EQ(Sum(img, 48, 54, 86, 92, 1), 0);
  scene.wheels[0].joint_angle = -0.2f;
  img = State(r.get(), scene);
  EXPECT_EQ(Sum(img, 40, 48, 86, 92, 1), 0);
  EXPECT_GT(Sum(img, 48, 53, 86, 92, 1), 20 * 200);
  scene.wheels[0].joint_angle = 0;
  // ABS: wheel 2 at x 225-250 (columns 21.6-24), blue-violet (51,0,255);
  // positive omega grows up from row 93.6, negative down.
  scene.wheels[2].omega = 50;  // 0.01*50*20 = 10 px = 1.2 rows up
  img = State(r.get(), scene);
  EXPECT_GT(Sum(img, 22, 24, 91, 94, 2), 2 * 200);
  EXPECT_EQ(Sum(img, 22, 24, 94, 96, 2), 0);
  scene.wheels[2].omega = -50;
  img = State(r.get(), scene);
  EXPECT_EQ(Sum(img, 22, 24, 90, 93, 2), 0);
  EXPECT_GT(Sum(img, 22, 24, 93, 96, 2), 2 * 200);
  scene.wheels[2].omega = 0;
  // Gyro: red bar from x 750 (column 72), -0.8*angVel*25 px wide.
  scene.hull_angular_velocity = -2.0f;  // +40 px -> columns 72-75.8
  img = State(r.get(), scene);
  EXPECT_GT(Sum(img, 72, 76, 86, 92, 0), 15 * 200);
  EXPECT_EQ(Sum(img, 60, 72, 86, 92, 0), 0);
}

TEST_P(RendererBackendTest, ZoomInShowsLessDetailAndABlackBorder) {
  auto r = MakeRenderer();
  auto red_pixels = [](const Image& img) {
    int n = 0;
    for (int row = 0; row < 84; ++row) {
      for (int col = 0; col < 96; ++col) n += IsHullRed(At(img, col, row));
    }
    return n;
  };
  const Pose pose = LoopRoad().centre[5];
  const Image first =
      State(r.get(), MakeCarScene(&LoopRoad().quads, pose, 0.02));
  const Image mid = State(r.get(), MakeCarScene(&LoopRoad().quads, pose, 0.5));
  const Image full = State(r.get(), MakeCarScene(&LoopRoad().quads, pose, 1.0));
  // At t = 0.02 the zoom is 0.912 px/unit: the whole playfield is ~55 px
  // wide, the sky above it is black, and the car is a speck.
  EXPECT_EQ(At(first, 48, 2), (Rgb{0, 0, 0}));
  EXPECT_EQ(At(first, 2, 2), (Rgb{0, 0, 0}));
  EXPECT_FALSE(At(full, 48, 2) == kBlackPx);
  EXPECT_LT(red_pixels(first), red_pixels(mid));
  EXPECT_LT(red_pixels(mid), red_pixels(full));
  EXPECT_GE(red_pixels(full), 12);
}

TEST_P(RendererBackendTest, SameSceneSameBitsAcrossInstances) {
  auto a = MakeRenderer();
  auto b = MakeRenderer();
  const Scene s1 =
      MakeCarScene(&LoopRoad().quads, LoopRoad().centre[33], 0.7, 0.3f);
  Scene s2 = MakeCarScene(&LoopRoad().quads, LoopRoad().centre[80], 3.0);
  s2.total_reward = -12.5;
  const Image a1 = State(a.get(), s1);
  const Image b2 = State(b.get(), s2);
  const Image b1 = State(b.get(), s1);
  const Image a1_again = State(a.get(), s1);
  EXPECT_EQ(a1, b1);
  EXPECT_EQ(a1, a1_again);
  EXPECT_NE(a1, b2);
}

// Mean absolute difference (in 1/255) of the state image against an area
// average of the same scene drawn at 1000x800 without anti-aliasing.
double ErrorAgainstReference(const Scene& scene, bool pygame_filter,
                             const std::string& backend) {
  auto r = MakeRenderer(/*offset=*/pygame_filter, backend);
  const Image state = State(r.get(), scene);
  auto big = CreateCanvas({"osmesa", 1000, 800, 1});
  EXPECT_TRUE(big.ok());
  DrawSceneOnCanvas(scene, /*draw_skids=*/false, big->get());
  Image surface(1000 * 800 * 3);
  (*big)->ReadRgb(surface.data());
  Image ref(kStateBytes);
  if (pygame_filter) {
    SmoothscaleShrink(surface.data(), 1000, 800, ref.data(), 96, 96);
  } else {
    cv::Mat src(800, 1000, CV_8UC3, surface.data());
    cv::Mat dst(96, 96, CV_8UC3, ref.data());
    cv::resize(src, dst, dst.size(), 0, 0, cv::INTER_AREA);
  }
  double sum = 0;
  for (int i = 0; i < kStateBytes; ++i) sum += std::abs(state[i] - ref[i]);
  return sum / kStateBytes;
}

TEST_P(RendererBackendTest, AntiAliasingMatchesAnAreaAveragedHighResDrawing) {
  const SyntheticRoad& loop = LoopRoad();
  struct Case {
    const char* name;
    Scene scene;
  };
  Scene rotated = MakeCarScene(&loop.quads, loop.centre[45], 2.0, -0.4f);
  rotated.hull.angle += 0.8f;
  rotated.hull_velocity = {10, 30};
  rotated.hull_angular_velocity = 1.5f;
  rotated.total_reward = 345.6;
  const std::vector<Case> cases = {
      {"straight", MakeCarScene(&StraightRoad().quads, {{0, 0}, 0}, 2.0)},
      {"curve with curbs", MakeCarScene(&loop.quads, loop.centre[34], 2.0)},
      {"zoom-in", MakeCarScene(&loop.quads, loop.centre[3], 0.3)},
      {"reset frame", MakeCarScene(&loop.quads, loop.centre[0], 0.02)},
      {"rotated", rotated},
  };
  for (const Case& c : cases) {
    const double area = ErrorAgainstReference(c.scene, false, GetParam());
    const double pygame = ErrorAgainstReference(c.scene, true, GetParam());
    EXPECT_LT(area, 3.0) << c.name;
    EXPECT_LT(pygame, 3.0) << c.name;
    EXPECT_GT(area + pygame, 0.0) << c.name;  // not comparing with itself
  }
}

TEST_P(RendererBackendTest, HumanViewIs600x400WithSkidTrails) {
  auto r = MakeRenderer();
  std::vector<SkidTrail> skids(1);
  for (int i = 0; i <= 10; ++i) skids[0].points.push_back({-20.0f, 10.0f + i});
  Scene scene = MakeCarScene(&StraightRoad().quads, {{0, 0}, 0}, 2.0);
  scene.skids = &skids;
  Image human(kHumanBytes);
  ASSERT_TRUE(r->RenderHuman(scene, human.data()).ok());
  // Car centre: (500, 600) of 1000x800 -> (300, 300) of 600x400.
  EXPECT_TRUE(IsHullRed(At(human, 300, 300, kHumanWidth)));
  // The trail at x = -20: 500 - 20*16.2 = 176 -> column 105.6; y = 15 ->
  // 600 - 15*16.2 = 357 -> row 178.5. Black on bg (skids on the road drawn
  // black here even where grass = false).
  EXPECT_EQ(At(human, 105, 178, kHumanWidth), (Rgb{0, 0, 0}));
  const Vec2 in_state = StatePixel(scene, {-20, 15});
  const Image state = State(r.get(), scene);
  EXPECT_FALSE(At(state, in_state.x, in_state.y) == kBlackPx);
}

INSTANTIATE_TEST_SUITE_P(Backends, RendererBackendTest,
                         ::testing::Values("osmesa", "cpu"));

}  // namespace
}  // namespace xgdrl::env
