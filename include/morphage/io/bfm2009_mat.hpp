/// \file bfm2009_mat.hpp
/// Deprecated forwarding header, kept for one release (removed in 0.3): include
/// <morphage/model/io/bfm2009_mat.hpp> instead. Define MORPHAGE_NO_DEPRECATED_HEADER_NOTES to silence the note.
#pragma once
#ifndef MORPHAGE_NO_DEPRECATED_HEADER_NOTES
#pragma message("morphage/io/bfm2009_mat.hpp is deprecated: include <morphage/model/io/bfm2009_mat.hpp> (removed in 0.3)")
#endif
#include "morphage/model/io/bfm2009_mat.hpp"
