// app/gnuplot.hpp -- drawing with gnuplot without a shell.
//
// The scripts name their files relative to their folder, so gnuplot runs there (and a
// script reruns there by hand). gnuplot is started directly with an argument vector: no
// name from a config or a folder ever reaches a shell. Strings a script takes from data
// (run names as titles or file names) go through gnuplot_quoted: gnuplot substitutes
// back-quoted commands in double-quoted strings but not in single-quoted ones.
#pragma once

#include <filesystem>
#include <string>

namespace granlab {

// Runs `gnuplot SCRIPT` in DIR, its messages discarded; true when gnuplot exited 0.
bool run_gnuplot(const std::filesystem::path& dir, const std::string& script);

// A gnuplot single-quoted string literal holding `s` ('' for a quote; line breaks as spaces).
std::string gnuplot_quoted(const std::string& s);

}  // namespace granlab
