/// \file block_sparse_cholesky.hpp
/// Deprecated forwarding header, kept for one release (removed in 0.3): include
/// <morphage/linalg/block_sparse_cholesky.hpp> instead. Define MORPHAGE_NO_DEPRECATED_HEADER_NOTES to silence the note.
#pragma once
#ifndef MORPHAGE_NO_DEPRECATED_HEADER_NOTES
#pragma message("morphage/registration/block_sparse_cholesky.hpp is deprecated: include <morphage/linalg/block_sparse_cholesky.hpp> (removed in 0.3)")
#endif
#include "morphage/linalg/block_sparse_cholesky.hpp"
