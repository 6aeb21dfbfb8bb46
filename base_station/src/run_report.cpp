#include "multilevel_mapping/base_station/run_report.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

namespace mlm::base_station {
namespace {

struct Event {
  std::string robot;
  const char* kind = "";
  double at_s = 0.0;
  std::optional<double> found_after_s;
};

std::vector<Event> localizationEvents(const std::map<std::string, RobotRunTrajectories>& robots,
                                      const FoundTolerance& tolerance, double max_dt_s) {
  std::vector<Event> events;
  for (const auto& [name, robot] : robots) {
    std::vector<Event> own;
    for (double at_s : robot.global_localizations_s) own.push_back({name, "global", at_s, {}});
    for (double at_s : trajectoryJumps(robot.ground_truth, kKidnapStepM)) {
      own.push_back({name, "kidnap", at_s, {}});
    }
    std::sort(own.begin(), own.end(), [](const Event& a, const Event& b) { return a.at_s < b.at_s; });
    for (std::size_t i = 0; i < own.size(); ++i) {
      const double until_s =
          i + 1 < own.size() ? own[i + 1].at_s : std::numeric_limits<double>::infinity();
      own[i].found_after_s = timeToFind(robot.localization, robot.ground_truth, own[i].at_s,
                                        until_s, tolerance, max_dt_s);
    }
    events.insert(events.end(), own.begin(), own.end());
  }
  return events;
}

// The longest time to find among the events of one kind; written as null when one was never
// found, left out when the kind did not occur.
void writeWorst(JsonWriter& json, const std::string& key, const std::vector<Event>& events,
                const std::string& kind) {
  bool any = false;
  bool all_found = true;
  double worst_s = 0.0;
  for (const Event& event : events) {
    if (event.kind != kind) continue;
    any = true;
    if (!event.found_after_s) {
      all_found = false;
    } else {
      worst_s = std::max(worst_s, *event.found_after_s);
    }
  }
  if (!any) return;
  if (all_found) {
    json.number(key, worst_s);
  } else {
    json.null(key);
  }
}

// The robot's localization outside the time it was being found: from each of its events to
// the end of the hold that found it (to its next event, or the run's end, when never found).
Trajectory outsideEvents(const std::string& robot, const RobotRunTrajectories& run,
                         const std::vector<Event>& events, double hold_s) {
  std::vector<std::pair<double, double>> windows;
  std::vector<const Event*> own;
  for (const Event& event : events) {
    if (event.robot == robot) own.push_back(&event);
  }
  for (std::size_t i = 0; i < own.size(); ++i) {
    const double next_s =
        i + 1 < own.size() ? own[i + 1]->at_s : std::numeric_limits<double>::infinity();
    const double end_s = own[i]->found_after_s
                             ? std::min(next_s, own[i]->at_s + *own[i]->found_after_s + hold_s)
                             : next_s;
    windows.emplace_back(own[i]->at_s, end_s);
  }
  Trajectory outside;
  for (const StampedPose& pose : run.localization) {
    const bool inside = std::any_of(windows.begin(), windows.end(), [&](const auto& window) {
      return pose.stamp_s >= window.first && pose.stamp_s < window.second;
    });
    if (!inside) outside.push_back(pose);
  }
  return outside;
}

double spanMin(const Trajectory& trajectory) {
  return trajectory.empty() ? 0.0 : (trajectory.back().stamp_s - trajectory.front().stamp_s) / 60.0;
}

void writeAxes(JsonWriter& json, const char* key, std::initializer_list<double> values,
               std::initializer_list<const char*> names) {
  json.beginObject(key);
  auto value = values.begin();
  for (const char* name : names) json.number(name, *value++);
  json.endObject();
}

}  // namespace

void writeLocalizationEvents(JsonWriter& json,
                             const std::map<std::string, RobotRunTrajectories>& robots,
                             const FoundTolerance& tolerance, double max_dt_s) {
  const std::vector<Event> events = localizationEvents(robots, tolerance, max_dt_s);
  if (events.empty()) return;
  json.beginObject("localization");
  json.beginObject("found_within");
  json.number("position_m", tolerance.position_m);
  json.number("yaw_rad", tolerance.yaw_rad);
  json.number("hold_s", tolerance.hold_s);
  json.endObject();
  writeWorst(json, "global_converge_s", events, "global");
  writeWorst(json, "kidnap_recover_s", events, "kidnap");
  json.beginArray("events");
  for (const Event& event : events) {
    json.beginObject();
    json.string("robot", event.robot);
    json.string("kind", event.kind);
    json.number("at_s", event.at_s);
    if (event.found_after_s) {
      json.number("found_after_s", *event.found_after_s);
    } else {
      json.null("found_after_s");
    }
    json.endObject();
  }
  json.endArray();
  json.beginObject("tracking");
  for (const auto& [name, run] : robots) {
    const auto ate = computeAte(outsideEvents(name, run, events, tolerance.hold_s),
                                run.ground_truth, max_dt_s);
    if (!ate) continue;
    json.beginObject(name);
    writeAxes(json, "ate_rmse_m", {ate->x_m, ate->y_m}, {"x", "y"});
    json.integer("samples", static_cast<long long>(ate->samples));
    json.endObject();
  }
  json.endObject();
  json.endObject();
}

void writePaperTables(JsonWriter& json, const std::map<std::string, RobotRunTrajectories>& robots,
                      double max_dt_s) {
  struct Scored {
    const RobotRunTrajectories* robot = nullptr;
    std::optional<AteResult> own, localized;
  };
  std::map<std::string, Scored> scored;
  const Scored* leader = nullptr;
  const Scored* follower = nullptr;
  for (const auto& [name, robot] : robots) {
    Scored& entry = scored[name];
    entry.robot = &robot;
    entry.own = computeAte(robot.estimate, robot.ground_truth, max_dt_s);
    entry.localized = computeAte(robot.localization, robot.ground_truth, max_dt_s);
    if (!entry.localized) continue;
    const Scored*& role = robot.leader ? leader : follower;
    if (!role) role = &entry;  // robots are in name order: the first of each role
  }
  const bool any_own = std::any_of(scored.begin(), scored.end(),
                                   [](const auto& entry) { return entry.second.own.has_value(); });
  if (!any_own && !leader && !follower) return;

  json.beginObject("paper_tables");
  if (any_own) {
    json.beginObject("table1_scan_registration_rmse_m");
    for (const auto& [name, entry] : scored) {
      if (entry.own) writeAxes(json, name.c_str(), {entry.own->x_m, entry.own->y_m, entry.own->z_m}, {"x", "y", "z"});
    }
    json.beginObject("paper");
    writeAxes(json, "leader", {0.26, 0.19, 0.31}, {"x", "y", "z"});
    writeAxes(json, "follower", {0.22, 0.24, 0.86}, {"x", "y", "z"});
    json.endObject();
    json.endObject();
  }
  if (leader) {
    const AteResult& ate = *leader->localized;
    json.beginObject("table2_leader_localization");
    json.number("x", ate.x_m);
    json.number("y", ate.y_m);
    json.number("z", ate.z_m);
    json.number("time_min", spanMin(leader->robot->ground_truth));
    writeAxes(json, "paper", {0.26, 0.32, 0.27, 14.64}, {"x", "y", "z", "time_min"});
    json.endObject();
  }
  if (follower) {
    const AteResult& ate = *follower->localized;
    json.beginObject("table3_follower_localization");
    json.number("x", ate.x_m);
    json.number("y", ate.y_m);
    json.number("time_min", spanMin(follower->robot->ground_truth));
    writeAxes(json, "paper", {0.02, 0.05, 12.10}, {"x", "y", "time_min"});
    json.endObject();
  }
  // Every localized robot's poses pooled: the root of the sample-weighted mean squares.
  double sum_x = 0.0, sum_y = 0.0, time_min = 0.0;
  std::size_t samples = 0;
  for (const auto& [name, entry] : scored) {
    if (!entry.localized) continue;
    const double n = static_cast<double>(entry.localized->samples);
    sum_x += n * entry.localized->x_m * entry.localized->x_m;
    sum_y += n * entry.localized->y_m * entry.localized->y_m;
    samples += entry.localized->samples;
    time_min += spanMin(entry.robot->ground_truth);
  }
  if (samples > 0) {
    json.beginObject("table4_multi_robot");
    json.number("x", std::sqrt(sum_x / static_cast<double>(samples)));
    json.number("y", std::sqrt(sum_y / static_cast<double>(samples)));
    json.number("time_min", time_min);
    writeAxes(json, "paper", {0.28, 0.37, 26.74}, {"x", "y", "time_min"});
    json.endObject();
  }
  json.endObject();
}

}  // namespace mlm::base_station
