#pragma once
// Loading a scene: YAML file + "--set path.to.key=value" overrides -> validated Scene.
//
// Contract: load_scene() either returns a Scene whose every value is in range and whose
// schedule is consistent (end_tick and cfd_steps_per_interval filled), or throws
// core::InputError whose message names the file, the line and the key, e.g.
//   "configs/die_filling.yaml:12: dem.dt: -1 is out of range (0, 0.01] (s)"
//   "--set dem.dt=abc: dem.dt: expected a number, got 'abc'"
// It reports unknown keys, wrong types, missing required keys, values out of range and
// inconsistent schedules (naming the numbers that do not fit).
#include <string>
#include <vector>

#include "common/config/scene.hpp"

namespace granair::config {

Scene load_scene(const std::string& path, const std::vector<std::string>& overrides = {});

// Same, from YAML text (tests); `source` names it in messages.
Scene load_scene_text(const std::string& text, const std::string& source,
                      const std::vector<std::string>& overrides = {});

// The scene reference as Markdown (docs/scene.md is this text).
std::string scene_reference_markdown();

}  // namespace granair::config
