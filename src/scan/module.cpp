// Placeholder translation unit so the scan library exists before its first sources land.
namespace metrobot::scan { int module_placeholder() { return 0; } }
