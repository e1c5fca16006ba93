// Running gnuplot on a script we wrote, with a clear error when it fails.
#pragma once

#include <string>

namespace nw::engine {

// Runs `gnuplot script` (the script's folder as working folder is not assumed: use absolute paths in the
// script), logs to `<script>.log`, and checks that `expected_png` exists afterwards.
// Throws std::runtime_error with gnuplot's message on failure.
void run_gnuplot(const std::string& script, const std::string& expected_png);

// A string as a gnuplot single-quoted literal.
std::string gnuplot_quote(const std::string& s);

}  // namespace nw::engine
