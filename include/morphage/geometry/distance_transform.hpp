/// \file distance_transform.hpp
/// Deprecated forwarding header, kept for one release (removed in 0.3): include
/// <morphage/image/distance_transform.hpp> instead. Define MORPHAGE_NO_DEPRECATED_HEADER_NOTES to silence the note.
#pragma once
#ifndef MORPHAGE_NO_DEPRECATED_HEADER_NOTES
#pragma message("morphage/geometry/distance_transform.hpp is deprecated: include <morphage/image/distance_transform.hpp> (removed in 0.3)")
#endif
#include "morphage/image/distance_transform.hpp"
