// A coroutine's stack switch. A stepped episode (module.cc) runs on a stack of its own, on
// the caller's thread (which holds the renderer's EGL context), and a step switches into it
// and back once each.
//
// swapcontext saves and restores the signal mask, a system call each way: 2.1 µs a round
// trip on the 2-core VM (measured), a twentieth of an ideal cycle of the loop. On x86-64
// the switch here keeps what the System V ABI has a callee keep (rbx, rbp, r12-r15, the
// stack pointer, the x87 and SSE control words), as Boost.Context's jump_fcontext does,
// and makes no system call. Elsewhere, under AddressSanitizer (which must see each switch)
// and with shadow stacks (CET), it is ucontext's; -DSERVOBENCH_UCONTEXT_SWITCH asks for
// ucontext's everywhere.
#pragma once

#include <cstddef>

#if defined(__x86_64__) && !defined(__SANITIZE_ADDRESS__) && !(defined(__CET__) && (__CET__ & 2)) && \
    !defined(SERVOBENCH_UCONTEXT_SWITCH)
#define SERVOBENCH_REGISTER_SWITCH 1
#else
#include <ucontext.h>
#endif

namespace servobench {

/// The saved state of a stack that is not running: a coroutine's, or its caller's while
/// the coroutine runs.
class StackContext {
 public:
  /// A context that, switched to, calls entry() on [stack, stack + bytes). entry must never
  /// return: it ends by switching to another context, and is never switched to again.
  void Make(char* stack, std::size_t bytes, void (*entry)());
  /// Saves the running stack's state into this and runs `to`, until something switches
  /// back to this.
  void SwitchTo(StackContext& to);

 private:
#ifdef SERVOBENCH_REGISTER_SWITCH
  void* stack_pointer_ = nullptr;   // where its saved registers lie, on its own stack
#else
  ucontext_t context_{};
#endif
};

}  // namespace servobench
