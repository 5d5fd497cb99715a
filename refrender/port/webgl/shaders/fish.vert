// Fish: an instanced billboard (centre, velocity, pose and
// size (the length) are per-instance attributes, glVertexAttribDivisor 1) facing the camera, twice as
// long as high; mirrored where the fish swims to the camera's left.
void main() {
    vec4 p = view * vec4(centre, 1.0);
    gl_Position = projection * vec4(p.x + corner.x * 0.5 * size, p.y + corner.y * 0.25 * size, p.z, p.w);
    bool left = velocity.x * mv[0][0] + velocity.y * mv[0][2] < 0.0;
    vUV = vec2(left ? 1.0 - uv.x : uv.x, uv.y);
    vPose = pose;
    vCentre = centre;
}
