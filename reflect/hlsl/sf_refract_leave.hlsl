// The ray t inside a glass of relative index eta meets its surface of outward unit
// normal n: float4(the direction out by Snell's law, the cosine outside), or past the
// critical angle float4(the mirror direction inside, -1.0).
float4 sf_refract_leave(float3 t, float3 n, float eta) {
    float c = clamp(dot(n, t), 0.0, 1.0);
    float k = 1.0 - eta * eta * (1.0 - c * c);
    if (k <= 0.0) {
        return float4(t - 2.0 * c * n, -1.0);
    }
    float root = sqrt(k);
    return float4(normalize(eta * t + (root - eta * c) * n), root);
}
