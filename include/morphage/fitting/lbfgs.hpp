/// \file lbfgs.hpp
/// Deprecated forwarding header, kept for one release (removed in 0.3): include
/// <morphage/optim/lbfgs.hpp> instead. Define MORPHAGE_NO_DEPRECATED_HEADER_NOTES to silence the note.
#pragma once
#ifndef MORPHAGE_NO_DEPRECATED_HEADER_NOTES
#pragma message("morphage/fitting/lbfgs.hpp is deprecated: include <morphage/optim/lbfgs.hpp> (removed in 0.3)")
#endif
#include "morphage/optim/lbfgs.hpp"
