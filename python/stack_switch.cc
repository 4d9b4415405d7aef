#include "python/stack_switch.h"

#ifdef SERVOBENCH_REGISTER_SWITCH

#include <cstdint>
#include <cstring>

// servobench_switch_stack(save, load): pushes the callee-saved registers and the control
// words onto the running stack, stores the stack pointer in *save, takes `load` as the
// stack pointer and pops the same from it: a return into whatever saved it there (or, the
// first time, into the entry function Make laid out).
extern "C" void servobench_switch_stack(void** save, void* load);
asm(R"(
  .pushsection .text
  .p2align 4
  .globl servobench_switch_stack
  .hidden servobench_switch_stack
  .type servobench_switch_stack, @function
servobench_switch_stack:
  pushq %rbp
  pushq %rbx
  pushq %r12
  pushq %r13
  pushq %r14
  pushq %r15
  subq $16, %rsp
  fnstcw (%rsp)
  stmxcsr 8(%rsp)
  movq %rsp, (%rdi)
  movq %rsi, %rsp
  fldcw (%rsp)
  ldmxcsr 8(%rsp)
  addq $16, %rsp
  popq %r15
  popq %r14
  popq %r13
  popq %r12
  popq %rbx
  popq %rbp
  ret
  .size servobench_switch_stack, .-servobench_switch_stack
  .popsection
)");

namespace servobench {

void StackContext::Make(char* stack, std::size_t bytes, void (*entry)()) {
  // The frame servobench_switch_stack pops, below a 16-byte aligned top: the control words
  // (the maker's, as a new thread inherits its creator's), six registers (zero, rbp's zero
  // ending frame-pointer walks), entry as the return address, and a null return address
  // for entry itself (which never returns; a null one also ends the unwinder's walk), so
  // that entry starts as a called function does, its stack pointer 8 past a multiple of 16.
  constexpr std::size_t kWords = 10;
  const auto top = (reinterpret_cast<std::uintptr_t>(stack) + bytes) & ~std::uintptr_t{15};
  auto* frame = reinterpret_cast<std::uint64_t*>(top - kWords * sizeof(std::uint64_t));
  std::memset(frame, 0, kWords * sizeof(std::uint64_t));
  std::uint16_t x87 = 0;
  std::uint32_t mxcsr = 0;
  asm volatile("fnstcw %0" : "=m"(x87));
  asm volatile("stmxcsr %0" : "=m"(mxcsr));
  std::memcpy(&frame[0], &x87, sizeof x87);
  std::memcpy(&frame[1], &mxcsr, sizeof mxcsr);
  frame[8] = reinterpret_cast<std::uint64_t>(entry);
  stack_pointer_ = frame;
}

void StackContext::SwitchTo(StackContext& to) { servobench_switch_stack(&stack_pointer_, to.stack_pointer_); }

}  // namespace servobench

#else

namespace servobench {

void StackContext::Make(char* stack, std::size_t bytes, void (*entry)()) {
  getcontext(&context_);
  context_.uc_stack.ss_sp = stack;
  context_.uc_stack.ss_size = bytes;
  context_.uc_link = nullptr;   // entry never returns
  makecontext(&context_, entry, 0);
}

void StackContext::SwitchTo(StackContext& to) { swapcontext(&context_, &to.context_); }

}  // namespace servobench

#endif
