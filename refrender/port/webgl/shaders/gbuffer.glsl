// The G-buffer write shared by sea.frag, sand.frag and rock.frag. The normal is encoded from
// the interpolated vNormal as it is: it is NOT renormalised.
void writeGBuffer(vec3 albedo, float w) {
    fragColor = vec4(albedo, 1.0);
    fragNormal = vec4(vNormal * 0.5 + 0.5, w);
    fragPosition = vec4(vPosition, w);
}
