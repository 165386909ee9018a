// Image error metrics against a reference, over the RGB channels.
#pragma once
#include "core/image.h"

namespace fdof {

// relMSE = mean over pixels and channels of (x - y)^2 / (y^2 + 0.01).
double relative_mse(const Image& image, const Image& reference);
double rmse(const Image& image, const Image& reference);
// PSNR in dB with peak 1 (values clamped to [0, 1] first, as a display would).
double psnr(const Image& image, const Image& reference);

}  // namespace fdof
