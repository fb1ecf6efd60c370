#pragma once
/// \file
/// Umbrella header of the session-file readers and writers (MetaBase CSV, reference.csv).
#include "imujoint/io/metabase_csv.hpp"
#include "imujoint/io/reference_csv.hpp"
