// Image error metrics against a reference, over the RGB channels.
#pragma once
#include "core/image.h"

namespace fdof {

// relMSE = mean over pixels and channels of (x - y)^2 / (y^2 + 0.01).
double relative_mse(const Image& image, const Image& reference);
double rmse(const Image& image, const Image& reference);
// PSNR in dB with peak 1 (values clamped to [0, 1] first, as a display would).
double psnr(const Image& image, const Image& reference);

// SSIM (Wang, Bovik, Sheikh and Simoncelli 2004) of one channel of two images, on the values
// as given: an 11 x 11 Gaussian window of standard deviation 1.5 pixels (normalised), C1 =
// (0.01 peak)^2, C2 = (0.03 peak)^2, the mean of the SSIM map over the windows that lie wholly
// inside the image (the paper's 'valid' region). Images narrower than 11 pixels shrink the
// window's radius to fit. 1 for identical images.
double ssim_channel(const Image& image, const Image& reference, int channel, double peak = 1.0);

// SSIM of what a display shows: each RGB channel clamped to [0, 1] and sRGB-encoded (as the
// PNG previews at exposure 0), SSIM per channel with peak 1, averaged over the three channels.
double ssim(const Image& image, const Image& reference);

}  // namespace fdof
