/*
 * xstate-size: prints the size in bytes of this CPU's standard-format XSAVE
 * area for the features the kernel enabled (CPUID leaf 0xD, sub-leaf 0, EBX),
 * which is the only length the host kernel takes for
 * PTRACE_SETREGSET(NT_X86_XSTATE). with-vcan compares it with the buffer of
 * user-mode-linux to decide whether linux.uml needs xstate_shim.so.
 * Exit 1 (and nothing printed) on a CPU without XSAVE.
 */
#include <cpuid.h>
#include <stdio.h>

int main(void) {
  unsigned a = 0, b = 0, c = 0, d = 0;
  if (__get_cpuid(1, &a, &b, &c, &d) == 0 || (c & bit_OSXSAVE) == 0) {
    return 1;
  }
  if (__get_cpuid_count(0xd, 0, &a, &b, &c, &d) == 0) {
    return 1;
  }
  printf("%u\n", b);
  return 0;
}
