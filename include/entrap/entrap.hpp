// Everything of entrap::core in one include: the scene and its geometry,
// the state, the controller interface and registry, AGENT and GRN, the
// simulation, scenario files, the indicators and statistics, the runner of
// many seeds and the run folder format. The render and robots libraries
// have their own headers (entrap/render/..., entrap/robots/...).
// entrap/detail/ holds what public types must show of their insides (not
// for calling); docs/reference/cpp-api.md lists the public surface.
#pragma once

#include "entrap/agent.hpp"
#include "entrap/controller.hpp"
#include "entrap/diff_drive.hpp"
#include "entrap/geometry.hpp"
#include "entrap/grn.hpp"
#include "entrap/indicator_params.hpp"
#include "entrap/indicators.hpp"
#include "entrap/json.hpp"
#include "entrap/navigation.hpp"
#include "entrap/params.hpp"
#include "entrap/random.hpp"
#include "entrap/run_folder.hpp"
#include "entrap/runner.hpp"
#include "entrap/scenario.hpp"
#include "entrap/scene.hpp"
#include "entrap/scene_spec.hpp"
#include "entrap/simulation.hpp"
#include "entrap/state.hpp"
#include "entrap/statistics.hpp"
#include "entrap/tuning.hpp"
#include "entrap/vec2.hpp"
#include "entrap/version.hpp"
