#pragma once
/// \file
/// Umbrella header of the file readers and writers: MetaBase CSV, reference.csv,
/// and the orientation CSV of `imujoint orient`.
#include "imujoint/io/metabase_csv.hpp"
#include "imujoint/io/orient_csv.hpp"
#include "imujoint/io/reference_csv.hpp"
