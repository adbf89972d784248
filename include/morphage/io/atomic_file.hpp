/// \file atomic_file.hpp
/// Deprecated forwarding header, kept for one release (removed in 0.3): include
/// <morphage/core/atomic_file.hpp> instead. Define MORPHAGE_NO_DEPRECATED_HEADER_NOTES to silence the note.
#pragma once
#ifndef MORPHAGE_NO_DEPRECATED_HEADER_NOTES
#pragma message("morphage/io/atomic_file.hpp is deprecated: include <morphage/core/atomic_file.hpp> (removed in 0.3)")
#endif
#include "morphage/core/atomic_file.hpp"
