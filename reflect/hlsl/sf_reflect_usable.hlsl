// A distance the cube map stores is usable when finite and positive (a texel that saw
// nothing stores +inf: the miss sentinel, never read as a far hit).
bool sf_reflect_usable(float stored) {
    return !(isinf(stored) || isnan(stored)) && stored > 0.0;
}
