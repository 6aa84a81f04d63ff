#include "explainer/card.h"

#include <algorithm>
#include <cstdio>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "explainer/explanation.h"
#include "transport/frame_codec.h"

namespace xgdrl::explainer {
namespace {

// Colours are BGR (OpenCV); the card is converted to RGB at the end.
const cv::Scalar kBackground(250, 250, 250);
const cv::Scalar kText(30, 30, 30);
const cv::Scalar kLearning(200, 120, 30);       // blue
const cv::Scalar kIntrospection(30, 140, 240);  // orange
const cv::Scalar kGreedy(200, 240, 200);        // light green
const cv::Scalar kAsked(40, 40, 200);           // red outline
constexpr int kScale = 3;                       // frame magnification
constexpr int kMargin = 16;
constexpr int kRow = 30;   // pixels per action row
constexpr int kBar = 280;  // pixels of a bar at P = 1

void Text(cv::Mat* img, const std::string& s, int x, int y, double scale = 0.5,
          int thickness = 1) {
  cv::putText(*img, s, {x, y}, cv::FONT_HERSHEY_SIMPLEX, scale, kText,
              thickness, cv::LINE_AA);
}

std::string Two(double v) {
  char b[32];
  std::snprintf(b, sizeof(b), "%.2f", v);
  return b;
}

}  // namespace

Status RenderCard(const proto::Explanation& e, int frame_size,
                  std::vector<uint8_t>* rgb, int* width, int* height) {
  if (e.actions_size() == 0) return InvalidArgumentError("no actions");
  const int frames = e.frames_size();
  const int tile = frame_size * kScale;
  const int w = std::max(kMargin * 2 + std::max(frames, 3) * (tile + kMargin),
                         kMargin * 2 + 230 + 2 * (kBar + 70));
  const int top = 56;
  const int frames_h = frames > 0 ? tile + 28 : 0;
  const int legend = 30;
  const int h = top + frames_h + legend + kRow * e.actions_size() + 60;
  cv::Mat img(h, w, CV_8UC3, kBackground);

  const bool why_not = e.question() == proto::WHY_NOT;
  const proto::ActionExplanation& asked = e.actions(e.asked_action());
  std::string title = (why_not ? "Why not action " : "Why action ") +
                      std::to_string(asked.action()) + " (" + asked.name() +
                      ")?";
  Text(&img, title, kMargin, 28, 0.75, 2);
  Text(&img,
       "weights v" + std::to_string(e.weights_version()) + "   " +
           e.state().source() + "   R_T " + Two(e.goal_reward()),
       kMargin, 48, 0.45);

  std::vector<uint8_t> pixels;
  for (int i = 0; i < frames; ++i) {
    XG_RETURN_IF_ERROR(transport::DecodeGrayFrame(e.frames(i), frame_size,
                                                  frame_size, &pixels));
    cv::Mat gray(frame_size, frame_size, CV_8UC1, pixels.data());
    cv::Mat big, colour;
    cv::resize(gray, big, {tile, tile}, 0, 0, cv::INTER_NEAREST);
    cv::cvtColor(big, colour, cv::COLOR_GRAY2BGR);
    const int x = kMargin + i * (tile + kMargin);
    colour.copyTo(img(cv::Rect(x, top, tile, tile)));
    Text(&img,
         i + 1 == frames ? "t (now)" : "t-" + std::to_string(frames - 1 - i), x,
         top + tile + 18, 0.45);
  }

  int y = top + frames_h;
  const int x_name = kMargin;
  const int x_bar1 = kMargin + 230;
  const int x_bar2 = x_bar1 + kBar + 70;
  // The first bar is the success network when there is one (calibrated when
  // the explainer has a calibration map), else the paper's P network.
  const bool success = e.actions_size() > 0 && e.actions(0).has_p_success();
  auto calibrated_success = [](const proto::ActionExplanation& a)
      -> const proto::CalibratedEstimate* {
    for (const proto::CalibratedEstimate& c : a.calibrated()) {
      if (c.method() == kMethodSuccess) return &c;
    }
    return nullptr;
  };
  const bool success_calibrated =
      success && calibrated_success(e.actions(0)) != nullptr;
  cv::rectangle(img, cv::Rect(x_bar1, y + 8, 14, 10), kLearning, cv::FILLED);
  Text(&img,
       success ? (success_calibrated ? "P success, calibrated"
                                     : "P success network (raw)")
       : e.p_learning_available() ? "P learning-based (P network)"
                                  : "P learning-based: no P network",
       x_bar1 + 20, y + 18, 0.45);
  cv::rectangle(img, cv::Rect(x_bar2, y + 8, 14, 10), kIntrospection,
                cv::FILLED);
  Text(&img, "P introspection-based (rectified)", x_bar2 + 20, y + 18, 0.45);
  y += legend;

  for (const proto::ActionExplanation& a : e.actions()) {
    const cv::Rect row(kMargin / 2, y, w - kMargin, kRow - 2);
    if (a.action() == e.greedy_action()) {
      cv::rectangle(img, row, kGreedy, cv::FILLED);
    }
    if (a.action() == e.asked_action() && a.action() != e.greedy_action()) {
      cv::rectangle(img, row, kAsked, 2);
    }
    Text(&img, std::to_string(a.action()) + " " + a.name(), x_name, y + 19,
         0.45, a.action() == e.greedy_action() ? 2 : 1);
    double first = a.p_learning();
    if (success) {
      const proto::CalibratedEstimate* c = calibrated_success(a);
      first = c != nullptr ? c->value() : a.p_success();
    }
    const double pl = std::clamp<double>(first, 0, 1);
    const bool first_available = success || e.p_learning_available();
    const double pi = std::clamp(a.p_introspection_rectified(), 0.0, 1.0);
    cv::rectangle(img, cv::Rect(x_bar1, y + 6, kBar, 14), {225, 225, 225},
                  cv::FILLED);
    if (first_available && pl > 0) {
      cv::rectangle(img, cv::Rect(x_bar1, y + 6, int(pl * kBar), 14), kLearning,
                    cv::FILLED);
    }
    Text(&img, first_available ? Two(pl) : "n/a", x_bar1 + kBar + 6, y + 19,
         0.45);
    cv::rectangle(img, cv::Rect(x_bar2, y + 6, kBar, 14), {225, 225, 225},
                  cv::FILLED);
    if (pi > 0) {
      cv::rectangle(img, cv::Rect(x_bar2, y + 6, int(pi * kBar), 14),
                    kIntrospection, cv::FILLED);
    }
    Text(&img, a.introspection_defined() ? Two(pi) : "0 (Q<=0)",
         x_bar2 + kBar + 6, y + 19, 0.45);
    y += kRow;
  }
  Text(&img,
       "green: the agent's choice (highest Q)" +
           std::string(e.asked_action() != e.greedy_action()
                           ? "   red outline: the asked action"
                           : ""),
       kMargin, y + 24, 0.45);

  cv::Mat out;
  cv::cvtColor(img, out, cv::COLOR_BGR2RGB);
  rgb->assign(out.data, out.data + out.total() * out.elemSize());
  *width = w;
  *height = h;
  return Status::Ok();
}

Status WriteCard(const proto::Explanation& e, int frame_size,
                 const std::string& path) {
  std::vector<uint8_t> rgb;
  int w = 0, h = 0;
  XG_RETURN_IF_ERROR(RenderCard(e, frame_size, &rgb, &w, &h));
  cv::Mat img(h, w, CV_8UC3, rgb.data());
  cv::Mat bgr;
  cv::cvtColor(img, bgr, cv::COLOR_RGB2BGR);
  bool ok = false;
  try {
    ok = cv::imwrite(path, bgr);
  } catch (const cv::Exception& ex) {
    return UnavailableError("cannot write " + path + ": " + ex.what());
  }
  if (!ok) return UnavailableError("cannot write " + path);
  return Status::Ok();
}

}  // namespace xgdrl::explainer
