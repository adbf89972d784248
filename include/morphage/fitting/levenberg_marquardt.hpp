/// \file levenberg_marquardt.hpp
/// Deprecated forwarding header, kept for one release (removed in 0.3): include
/// <morphage/optim/levenberg_marquardt.hpp> instead. Define MORPHAGE_NO_DEPRECATED_HEADER_NOTES to silence the note.
#pragma once
#ifndef MORPHAGE_NO_DEPRECATED_HEADER_NOTES
#pragma message("morphage/fitting/levenberg_marquardt.hpp is deprecated: include <morphage/optim/levenberg_marquardt.hpp> (removed in 0.3)")
#endif
#include "morphage/optim/levenberg_marquardt.hpp"
