// The sea cube: w = 0 marks "no object here".
void main() {
    writeGBuffer(seaColor, 0.0);
}
