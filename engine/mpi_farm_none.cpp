// The MPI farm in a build without MPI (CMake found none): every use says so. The real one is
// engine/mpi_farm.cpp, compiled instead when MPI is found.
#include "engine/mpi_farm.hpp"

namespace nw::engine {

namespace {
[[noreturn]] void no_mpi() {
  throw MpiError(
      "this build of neurowalk has no MPI (configured with NW_WITH_MPI=OFF or where CMake found none); install "
      "libopenmpi-dev and openmpi-bin (`make deps`), configure and build again, or run without --mpi");
}
}  // namespace

struct MpiFarm::Impl {};

bool mpi_available() { return false; }

MpiFarm::MpiFarm(std::size_t, MpiSessionFactory) { no_mpi(); }
MpiFarm::~MpiFarm() = default;
int MpiFarm::rank() const { return 0; }
int MpiFarm::ranks() const { return 1; }
void MpiFarm::serve() { no_mpi(); }
void MpiFarm::start_session(const std::string&) { no_mpi(); }
std::vector<std::string> MpiFarm::run(std::vector<std::string>, bool) { no_mpi(); }
std::size_t MpiFarm::slots() const { return 0; }
std::vector<std::size_t> MpiFarm::rank_threads() const { return {}; }
MpiFarmStats MpiFarm::stats() const { return {}; }

}  // namespace nw::engine
