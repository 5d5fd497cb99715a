// The final (lighting) pass over the cube-map G-buffer (GLSL ES 3.00 twin of final.frag).
const int LIGHT = 1, CAUSTICS = 2, SURFACE = 4, FOG = 8;

// The original's ComputeVector: the view direction through this fragment's centre.
vec3 computeVector() {
    vec2 ind = -1.0 + 2.0 * gl_FragCoord.xy / size;
    return normalize(-mv[2].xyz + mv[0].xyz * ind.x + mv[1].xyz * ind.y);
}

float causticsTriplanar(vec3 p, vec3 n) {
    vec3 s = p * stretch;
    float cx = texture(caustics, vec3(s.x + time, s.y, s.z)).a;
    float cy = texture(caustics, vec3(s.x, s.y + time, s.z)).a;
    float cz = texture(caustics, vec3(s.x, s.y, s.z + time)).a;
    return cx * abs(n.x) + cy * abs(n.y) + cz * abs(n.z);
}

void main() {
    vec3 dir = computeVector();
    vec3 albedo = texture(gColor, dir).rgb;
    vec3 encoded = texture(gNormal, dir).rgb;
    vec4 p = texture(gPosition, dir);
    vec3 c;
    if (p.w == 0.0) {
        // No object: the open sea, and above it the water surface.
        c = seaColor;
        if ((terms & SURFACE) != 0 && dir.y > surfaceLimit) {
            float dist = waterLevel / dir.y;
            vec2 q = vec2(dir.x * dist, dir.z * dist);
            float shimmer = texture(caustics, vec3(q.x * surfaceStretch + time, q.y * surfaceStretch,
                                                   time * 0.5)).a;
            c = mix(c, surfaceColor, shimmer * smoothstep(surfaceLimit, 1.0, dir.y));
        }
    } else {
        vec3 n = normalize(encoded * 2.0 - 1.0);
        float ndl = dot(n, lightDir);
        if ((terms & LIGHT) != 0) {
            // Phong without the specular term: ambient + diffuse where N.L > 0.
            c = albedo * ambient;
            if (ndl > 0.0)
                c = c + albedo * lightColor * ndl;
        } else {
            c = albedo;
        }
        if ((terms & CAUSTICS) != 0 && ndl > 0.0) {
            // Caustics are focused sunlight: light the albedo reflects, on faces that see the sun.
            float k = causticsTriplanar(p.xyz, n) * causticStrength;
            c = c + albedo * lightColor * k;
        }
        if ((terms & FOG) != 0)
            c = fog(c, length(p.xyz), fogDistance);
    }
    fragColor = vec4(c, 1.0);
}
