// The sea cube (twin of static.sea_fragment): w = 0 marks "no object here".
void main() {
    writeGBuffer(seaColor, 0.0);
}
