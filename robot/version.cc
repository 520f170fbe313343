namespace fbn::robot {
const char* Version() { return "0.1.0"; }
}  // namespace fbn::robot
