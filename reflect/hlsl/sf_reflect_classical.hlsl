// Classical environment mapping: the reflection direction alone, as if the
// environment were infinitely far. Returns float4(direction, code 0).
float4 sf_reflect_classical(float3 x, float3 r) {
    return float4(r, 0.0);
}
