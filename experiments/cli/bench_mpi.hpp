// `neurowalk bench --farm --mpi` (under mpirun): the MPI farm's dispatch overhead, message sizes and
// efficiency over the thread farm, measured on rank 0 (the other ranks serve). docs/campaigns.md.
#pragma once

#include <cstddef>
#include <string>

#include <nlohmann/json.hpp>

#include "engine/mpi_farm.hpp"

namespace nw::cli {

// `campaign`: the config run on both farms ("" = skip that part).
nlohmann::json mpi_farm_bench(engine::MpiFarm& farm, const std::string& campaign);

}  // namespace nw::cli
