#pragma once
// The wire format of guidanced (CONTRACT.md section 4; docs/api.md): the `hello` and `state` messages,
// binary image frames, error bodies and strict readers for request bodies. Angles are radians in the
// code and degrees on the wire (`*_deg`).
#include "guidance/core/robot.h"
#include "guidance/core/snapshot.h"
#include "sim/files/scenario.h"

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include <memory>
#include <optional>
#include <string>
#include <variant>

namespace server {

inline constexpr const char* kVersion = WALKGUIDE_VERSION;
inline constexpr int kProtocolVersion = 1;

// Limits on numbers accepted in request bodies: anything larger is surely a mistake (or an attack).
struct InputLimits {
  double max_abs_coordinate = 1.0e4;  // m
  double min_tolerance = 0.01;        // m
  double max_tolerance = 10.0;        // m
};

nlohmann::json StateJson(const guidance::Snapshot& s);
nlohmann::json HelloJson(const guidance::Snapshot* latest, const sim::Scenario& scenario,
                         const guidance::RobotModel& robot, const std::string& default_images);
// {"error": {"code": code, "message": message}}
std::string ErrorBody(const std::string& code, const std::string& message);
// {"type": "error", "error": {...}}: the WebSocket form.
std::string WsError(const std::string& code, const std::string& message);

// A binary image frame: 4-byte big-endian length N of the JSON header, N bytes of JSON
// {"seq", "camera", "width", "height", "encoding"}, then the encoded image.
// Empty when the image is empty or cannot be encoded.
std::shared_ptr<const std::string> EncodeImageFrame(unsigned long seq, const char* camera, const cv::Mat& image,
                                                    int jpeg_quality);
struct ImageFrameHeader {
  unsigned long seq = 0;
  std::string camera, encoding;
  int width = 0, height = 0;
  std::size_t payload_offset = 0;
};
// Reads a frame's header back (for clients and tests); empty when malformed.
std::optional<ImageFrameHeader> DecodeImageFrameHeader(const std::string& frame);

// Strict body readers: the value, or the message naming the JSON path ("goal.x: expected a number").
template <class T>
using Parsed = std::variant<T, std::string>;
// {"x": m, "y": m, "tolerance": m (optional, default 0.15)}; no other keys. Range checks only
// (the area check is the caller's, it yields 422 rather than 400).
Parsed<guidance::Goal> ParseGoalBody(const nlohmann::json& j, const InputLimits& limits = {});

enum class ImageSubscription { kNone, kLeft, kBoth };
std::optional<ImageSubscription> ParseImageSubscription(const std::string& s);
const char* Name(ImageSubscription s);

}  // namespace server
