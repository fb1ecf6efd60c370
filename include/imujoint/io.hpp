#pragma once
/// \file
/// Umbrella header of the file readers and writers: MetaBase CSV, reference.csv,
/// the orientation CSV of `imujoint orient`, and the JSON writer.
#include "imujoint/io/csv_text.hpp"
#include "imujoint/io/json_writer.hpp"
#include "imujoint/io/metabase_csv.hpp"
#include "imujoint/io/orient_csv.hpp"
#include "imujoint/io/reference_csv.hpp"
