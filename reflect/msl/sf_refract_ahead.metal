// Where the exit search of a piece of ray x + t d inside a glass starts (x relative to
// the glass's centre, on or inside its surface; low, high its bounding box): half the
// shorter of the chord of the sphere about the centre through x and the way to the
// box, at least 1e-4 along (the residual is zero at x itself).
float sf_refract_ahead(float3 x, float3 t, float3 low, float3 high) {
    float3 safe = select(t, float3(1e-30), abs(t) < float3(1e-30));
    float3 far = max((low - x) / safe, (high - x) / safe);
    float ahead = min(far.x, min(far.y, far.z));
    float chord = -2.0 * dot(x, t);
    if (chord > 0.0) {
        ahead = min(ahead, chord);
    }
    ahead *= 0.5;
    if (!(ahead >= 1e-4) || isinf(ahead)) {
        ahead = 1e-4;
    }
    return ahead;
}
