// SPDX-License-Identifier: MIT
#pragma once
// the results of the laws (ContactResult, law_traits) lives in core/ (the vocabulary every layer above uses); this header keeps the
// contact/ include path of earlier versions working.
#include <granule/core/contact_results.hpp>
