// Map documents (see scenario.h for the format). The parser is strict so a typo in a hand-written
// map is an error naming the field instead of a silently different world.
#include <cmath>
#include <initializer_list>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "engine/env/scenario.h"

namespace engine {
namespace {

using nlohmann::json;

constexpr float kDefaultArenaHalfWidth_m = 4.0f;
constexpr double kDegToRad = 3.14159265358979323846 / 180.0;

Status Bad(const std::string& field, const std::string& reason) {
  return Status::InvalidArgument(field, reason);
}

Status CheckKeys(const json& object, const std::string& prefix,
                 std::initializer_list<const char*> allowed) {
  for (auto it = object.begin(); it != object.end(); ++it) {
    bool known = false;
    for (const char* key : allowed) known = known || it.key() == key;
    if (!known) return Bad(prefix + it.key(), "unknown key");
  }
  return Status::Ok();
}

StatusOr<float> ReadNumber(const json& j, const std::string& field) {
  if (!j.is_number()) return Bad(field, "must be a number");
  const double v = j.get<double>();
  if (!std::isfinite(v) || !std::isfinite(static_cast<float>(v)))
    return Bad(field, "must be a finite number");
  return static_cast<float>(v);
}

// [a, b] of two finite numbers.
StatusOr<Vec2> ReadPair(const json& j, const std::string& field) {
  if (!j.is_array() || j.size() != 2) return Bad(field, "must be an array of 2 numbers");
  for (const json& v : j) {
    if (!v.is_number()) return Bad(field, "must be an array of 2 numbers");
    const double d = v.get<double>();
    if (!std::isfinite(d) || !std::isfinite(static_cast<float>(d)))
      return Bad(field, "must hold finite numbers");
  }
  return Vec2{static_cast<float>(j[0].get<double>()), static_cast<float>(j[1].get<double>())};
}

bool InArena(Vec2 p, float half_width_m) {
  return std::fabs(p.x) <= half_width_m && std::fabs(p.y) <= half_width_m;
}

StatusOr<Vec2> ReadPoint(const json& j, const std::string& field, float half_width_m) {
  StatusOr<Vec2> p = ReadPair(j, field);
  if (!p.ok()) return p;
  if (!InArena(*p, half_width_m))
    return Bad(field, "lies outside the arena (|x|, |y| <= arena_half_width_m)");
  return p;
}

StatusOr<Vec2> ReadRequiredPoint(const json& object, const char* key, float half_width_m) {
  const auto it = object.find(key);
  if (it == object.end()) return Bad(key, "is required");
  return ReadPoint(*it, key, half_width_m);
}

StatusOr<Vec2> ReadSize(const json& j, const std::string& field) {
  StatusOr<Vec2> s = ReadPair(j, field);
  if (!s.ok()) return s;
  if (s->x <= 0.0f || s->y <= 0.0f) return Bad(field, "width and height must be > 0");
  return s;
}

const json* Find(const json& object, const char* key) {
  const auto it = object.find(key);
  return it == object.end() ? nullptr : &*it;
}

StatusOr<Obstacle> ReadObstacle(const json& j, const std::string& field, float half_width_m) {
  if (!j.is_object()) return Bad(field, "must be an object");
  const std::string prefix = field + ".";
  const json* type = Find(j, "type");
  if (type == nullptr) return Bad(prefix + "type", "is required");
  if (!type->is_string()) return Bad(prefix + "type", "must be a string");
  const std::string kind = type->get<std::string>();

  Obstacle obstacle;
  if (kind == "rect" || kind == "rotated_rect") {
    const bool rotated = kind == "rotated_rect";
    ENGINE_RETURN_IF_ERROR(rotated ? CheckKeys(j, prefix, {"type", "center", "size", "angle_deg"})
                                   : CheckKeys(j, prefix, {"type", "center", "size"}));
    const json* center_j = Find(j, "center");
    if (center_j == nullptr) return Bad(prefix + "center", "is required");
    StatusOr<Vec2> center = ReadPoint(*center_j, prefix + "center", half_width_m);
    if (!center.ok()) return center.status();
    const json* size_j = Find(j, "size");
    if (size_j == nullptr) return Bad(prefix + "size", "is required");
    StatusOr<Vec2> size = ReadSize(*size_j, prefix + "size");
    if (!size.ok()) return size.status();
    float angle_rad = 0.0f;
    if (rotated) {
      const json* angle_j = Find(j, "angle_deg");
      if (angle_j == nullptr) return Bad(prefix + "angle_deg", "is required");
      StatusOr<float> angle_deg = ReadNumber(*angle_j, prefix + "angle_deg");
      if (!angle_deg.ok()) return angle_deg.status();
      angle_rad = static_cast<float>(static_cast<double>(*angle_deg) * kDegToRad);
    }
    obstacle = rotated ? MakeRotatedRect(center->x, center->y, size->x, size->y, angle_rad)
                       : MakeRect(center->x, center->y, size->x, size->y);
    for (const Vec2& corner : obstacle.points)
      if (!InArena(corner, half_width_m)) return Bad(field, "extends outside the arena");
  } else if (kind == "polyline") {
    ENGINE_RETURN_IF_ERROR(CheckKeys(j, prefix, {"type", "points", "closed"}));
    const json* points = Find(j, "points");
    if (points == nullptr) return Bad(prefix + "points", "is required");
    if (!points->is_array() || points->size() < 2)
      return Bad(prefix + "points", "must be an array of at least 2 points");
    for (size_t i = 0; i < points->size(); ++i) {
      StatusOr<Vec2> p =
          ReadPoint((*points)[i], prefix + "points[" + std::to_string(i) + "]", half_width_m);
      if (!p.ok()) return p.status();
      obstacle.points.push_back(*p);
    }
    obstacle.closed = false;
    if (const json* closed = Find(j, "closed")) {
      if (!closed->is_boolean()) return Bad(prefix + "closed", "must be true or false");
      obstacle.closed = closed->get<bool>();
    }
  } else {
    return Bad(prefix + "type",
               "must be \"rect\", \"rotated_rect\" or \"polyline\", got \"" + kind + "\"");
  }
  return obstacle;
}

json PointJson(Vec2 p) { return json::array({static_cast<double>(p.x), static_cast<double>(p.y)}); }

}  // namespace

// Required keys: start, goal, obstacles. Optional: arena_half_width_m (default 4, the reference
// arena) and a polyline's "closed" (default false).
StatusOr<World> ParseMapJson(const std::string& json_text) {
  json doc;
  try {
    doc = json::parse(json_text);
  } catch (const json::exception& e) {  // parse_error, or out_of_range for numbers like 1e999
    return Bad("map_json", std::string("is not valid JSON: ") + e.what());
  }
  if (!doc.is_object()) return Bad("map_json", "must be a JSON object");
  ENGINE_RETURN_IF_ERROR(CheckKeys(doc, "", {"arena_half_width_m", "start", "goal", "obstacles"}));

  World world;
  world.arena_half_width_m = kDefaultArenaHalfWidth_m;
  if (const json* half = Find(doc, "arena_half_width_m")) {
    StatusOr<float> h = ReadNumber(*half, "arena_half_width_m");
    if (!h.ok()) return h.status();
    if (*h <= 0.0f) return Bad("arena_half_width_m", "must be > 0");
    world.arena_half_width_m = *h;
  }
  StatusOr<Vec2> start = ReadRequiredPoint(doc, "start", world.arena_half_width_m);
  if (!start.ok()) return start.status();
  world.start = *start;
  StatusOr<Vec2> goal = ReadRequiredPoint(doc, "goal", world.arena_half_width_m);
  if (!goal.ok()) return goal.status();
  world.goal = *goal;
  const json* obstacles = Find(doc, "obstacles");
  if (obstacles == nullptr) return Bad("obstacles", "is required");
  if (!obstacles->is_array()) return Bad("obstacles", "must be an array");
  for (size_t i = 0; i < obstacles->size(); ++i) {
    StatusOr<Obstacle> o = ReadObstacle((*obstacles)[i], "obstacles[" + std::to_string(i) + "]",
                                        world.arena_half_width_m);
    if (!o.ok()) return o.status();
    world.obstacles.push_back(std::move(*o));
  }
  world.BuildSegments();
  return world;
}

// Every obstacle is written as a polyline of its outline vertices, so the round trip through
// ParseMapJson reproduces the segments exactly (floats survive the trip through double text).
std::string WorldToJson(const World& world) {
  json obstacles = json::array();
  for (const Obstacle& o : world.obstacles) {
    json points = json::array();
    for (const Vec2& p : o.points) points.push_back(PointJson(p));
    obstacles.push_back(
        {{"type", "polyline"}, {"points", std::move(points)}, {"closed", o.closed}});
  }
  const json doc = {{"arena_half_width_m", static_cast<double>(world.arena_half_width_m)},
                    {"start", PointJson(world.start)},
                    {"goal", PointJson(world.goal)},
                    {"obstacles", std::move(obstacles)}};
  return doc.dump(2);
}

}  // namespace engine
