// The replay page: one self-contained HTML file per run (no network, opens
// from disk) with the run's data embedded; play, pause, step, scrub, speed;
// toggles for trails, sectors and agent ids; hover for an agent's id, target
// and speed; a timeline of sector occupancy per target with the entrapment
// moments marked.
#pragma once

#include "entrap/export.hpp"

#include <filesystem>
#include <string>
#include <vector>

#include "entrap/render/render.hpp"

ENTRAP_PUBLIC_BEGIN

namespace entrap {

// Writes the replay page of `run` to `out`.
void write_replay(const RunRecord& run, const std::filesystem::path& out);
// Writes one page showing several runs side by side on the same step (for
// example AGENT and GRN on one seed), each with its title.
void write_replay(const std::vector<const RunRecord*>& runs, const std::vector<std::string>& titles, const std::filesystem::path& out);

}  // namespace entrap

ENTRAP_PUBLIC_END
