/// \file mesh_arrays.hpp
/// Deprecated forwarding header, kept for one release (removed in 0.3): include
/// <morphage/geometry/mesh_arrays.hpp> instead. Define MORPHAGE_NO_DEPRECATED_HEADER_NOTES to silence the note.
#pragma once
#ifndef MORPHAGE_NO_DEPRECATED_HEADER_NOTES
#pragma message("morphage/geometry/detail/mesh_arrays.hpp is deprecated: include <morphage/geometry/mesh_arrays.hpp> (removed in 0.3)")
#endif
#include "morphage/geometry/mesh_arrays.hpp"
