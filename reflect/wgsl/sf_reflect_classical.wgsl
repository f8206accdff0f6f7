// Classical environment mapping: the reflection direction alone, as if the
// environment were infinitely far. Returns vec4(direction, code 0).
fn sf_reflect_classical(x: vec3<f32>, r: vec3<f32>) -> vec4<f32> {
    return vec4<f32>(r, 0.0);
}
