/// \file synthetic_curves.hpp
/// Deprecated forwarding header, kept for one release (removed in 0.3): include
/// <morphage/synth/synthetic_curves.hpp> instead. Define MORPHAGE_NO_DEPRECATED_HEADER_NOTES to silence the note.
#pragma once
#ifndef MORPHAGE_NO_DEPRECATED_HEADER_NOTES
#pragma message("morphage/wrinkle/synthetic_curves.hpp is deprecated: include <morphage/synth/synthetic_curves.hpp> (removed in 0.3)")
#endif
#include "morphage/synth/synthetic_curves.hpp"
