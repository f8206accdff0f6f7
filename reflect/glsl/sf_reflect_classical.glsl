// Classical environment mapping: the reflection direction alone, as if the
// environment were infinitely far. Returns vec4(direction, code 0).
vec4 sf_reflect_classical(vec3 x, vec3 r) {
    return vec4(r, 0.0);
}
