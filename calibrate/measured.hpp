// calibrate/measured.hpp -- measured triaxial curves and their test programme, read from
// the CSV format of ../shared/data/karlsruhe_fine_sand_TMD_drained_triaxial_curves.csv.
//
// Curves file: lines starting with '#' are comments; the first other line names the
// columns; then one row per record. Required columns (any order; others are ignored):
//   test_id      the test's name (rows of one test together, eps_a increasing)
//   eps_a_pct    axial strain, percent, compression positive
//   eps_v_pct    volumetric strain, percent, with the sign convention DECLARED by the
//                caller (EpsVSign): the file does not say, and nothing is guessed
//   sigma_r_*    radial (cell) effective stress; unit kPa, MPa or Pa by the suffix
//   sigma_v_*    axial effective stress, same units
// Optional: sigma_2_* (the intermediate stress of a true triaxial test).
// Programme file: test_id, sigma_r0_* (stress at the start of shearing), e0; optional
// Dr0_pct (relative density, percent); other columns are ignored.
//
// Read as spreadsheets write CSV: a UTF-8 byte order mark, CRLF line ends, cells in
// double quotes (RFC 4180), a '+' before a number, rows of empty cells and column names
// in any letter case are all taken; a test with two programme rows is an error.
//
// Internally: strains as fractions, eps_v dilation positive (seed 004 eq. 14, as the
// engine's macro.csv), stresses in Pa. Errors (DataError) name the file and line.
#pragma once

#include "features.hpp"

#include <cmath>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace granlab {

// Bad measured data: "FILE:LINE: what". The CLI exits with 2.
struct DataError : std::runtime_error {
  DataError(const std::string& file, long line, const std::string& what)
      : std::runtime_error(file + (line > 0 ? ":" + std::to_string(line) : std::string()) + ": " + what) {}
};

enum class EpsVSign { dilation_positive, contraction_positive };

struct MeasuredTest {
  std::string id;
  TriaxialCurve curve;        // fractions, Pa, eps_v dilation positive
  double sigma3_0 = 0;        // Pa, cell stress at the start of shearing (programme)
  double e0 = 0;              // void ratio at the start of shearing (programme)
  double relative_density = NAN;  // Dr0 as a fraction, when the programme gives it
  // Rows whose eps_a is below an earlier row's (an unloading-reloading loop, the unloading
  // at a test's end, a digitised curve's jitter) are left out: the loading envelope is
  // compared. How many, and the file and line of the first.
  int rows_left_out = 0;
  std::string left_out_file;  // where the first is
  long left_out_line = 0;
};

// One line per test with rows left out, for the user to read.
std::vector<std::string> measured_notes(const std::map<std::string, MeasuredTest>& tests);

// A line for the user when some of test `id`'s readings past zero and up to `max_strain`
// lie within two wave transits of the model's shear start (`transit`, lab/run.hpp's
// wave_transit_strain): there the model's curve is the platens' start, a stress wave
// crossing the specimen, and not the material that a laboratory's slow test reads. A
// start ramped over at least those two transits (`ramp`) smooths it: no line then, nor
// without a transit (0). Empty when none.
std::string start_transient_note(const std::string& id, const TriaxialCurve& measured, double transit, double ramp,
                                 double max_strain);

// Reads every test of the curve files, joined with its programme row. A test without a
// programme row, a missing column, an unknown unit, a non-number, a test whose eps_a runs
// backwards over half its rows or more (reversed, or not a loading curve) or a test id
// that appears in two files is a DataError.
std::map<std::string, MeasuredTest> read_measured(const std::vector<std::string>& curve_files,
                                                  const std::string& programme_file, EpsVSign sign);

}  // namespace granlab
