// Where x + r d leaves the box [low, high] (relative to the reference point); negative
// when x is not inside the box.
float sf_reflect_box_exit(float3 x, float3 r, float3 low, float3 high) {
    if (any(x <= low) || any(x >= high)) {
        return -1.0;
    }
    float3 safe = select(r, float3(1e-30), abs(r) < float3(1e-30));
    float3 t1 = (low - x) / safe;
    float3 t2 = (high - x) / safe;
    float3 far = max(t1, t2);
    return min(far.x, min(far.y, far.z));
}
