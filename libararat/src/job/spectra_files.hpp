#pragma once
// Small text tables used by jobs: spectra (wavelength value) and RSR CSVs.
#include <string>
#include <vector>

#include "ararat/core/spectrum.hpp"

namespace ararat::io {

/// Two numeric columns (wavelength_nm, value); '#' comments; commas or blanks between fields.
/// Throws ParseError with file:line for bad rows, IoError for a missing file.
Tabulated read_spectrum_file(const std::string& path);

/// RSR table: wavelength_nm, then one response column per band; an optional header row names
/// the bands. Throws ParseError / JobError.
WavebandSet read_rsr_file(const std::string& path);

}  // namespace ararat::io
