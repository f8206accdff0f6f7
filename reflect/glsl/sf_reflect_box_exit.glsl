// Where x + r d leaves the box [low, high] (relative to the reference point); negative
// when x is not inside the box.
float sf_reflect_box_exit(vec3 x, vec3 r, vec3 low, vec3 high) {
    if (any(lessThanEqual(x, low)) || any(greaterThanEqual(x, high))) {
        return -1.0;
    }
    vec3 safe = mix(r, vec3(1e-30), lessThan(abs(r), vec3(1e-30)));
    vec3 t1 = (low - x) / safe;
    vec3 t2 = (high - x) / safe;
    vec3 far = max(t1, t2);
    return min(far.x, min(far.y, far.z));
}
