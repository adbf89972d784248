/// \file large_buffer.hpp
/// Deprecated forwarding header, kept for one release (removed in 0.3): include
/// <morphage/core/large_buffer.hpp> instead. Define MORPHAGE_NO_DEPRECATED_HEADER_NOTES to silence the note.
#pragma once
#ifndef MORPHAGE_NO_DEPRECATED_HEADER_NOTES
#pragma message("morphage/core/detail/large_buffer.hpp is deprecated: include <morphage/core/large_buffer.hpp> (removed in 0.3)")
#endif
#include "morphage/core/large_buffer.hpp"
