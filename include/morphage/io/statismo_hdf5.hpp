/// \file statismo_hdf5.hpp
/// Deprecated forwarding header, kept for one release (removed in 0.3): include
/// <morphage/model/io/statismo_hdf5.hpp> instead. Define MORPHAGE_NO_DEPRECATED_HEADER_NOTES to silence the note.
#pragma once
#ifndef MORPHAGE_NO_DEPRECATED_HEADER_NOTES
#pragma message("morphage/io/statismo_hdf5.hpp is deprecated: include <morphage/model/io/statismo_hdf5.hpp> (removed in 0.3)")
#endif
#include "morphage/model/io/statismo_hdf5.hpp"
