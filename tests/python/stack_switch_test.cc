// The stepped episodes' stack switch (python/stack_switch.h): a coroutine that runs on its
// own stack keeps its state across switches and so does its caller, each keeps its own
// floating-point rounding mode, exceptions unwind within the coroutine's stack, and a
// deep call chain runs there.
#include "python/stack_switch.h"

#include <cfenv>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

namespace servobench {
namespace {

// one coroutine at a time, as a stepped episode: its entry finds it here
struct Coroutine {
  StackContext caller, self;
  std::vector<char> stack = std::vector<char>(size_t{4} << 20);
  std::vector<long> yielded;
  bool finished = false;
  void Yield() { self.SwitchTo(caller); }
};
Coroutine* current = nullptr;

void RunToEnd(Coroutine& c, void (*entry)()) {
  current = &c;
  c.self.Make(c.stack.data(), c.stack.size(), entry);
  while (!c.finished) c.caller.SwitchTo(c.self);
}

void Finish() {
  current->finished = true;
  current->Yield();   // never resumed
}

void Counter() {
  alignas(16) char aligned[16] = {};   // placed as the ABI's stack alignment places it
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(aligned) % 16, 0u);
  long sum = 0;
  double product = 1.0;
  for (long i = 0; i < 1000; ++i) {
    sum += i;
    product *= 1.001;
    current->yielded.push_back(sum);
    current->Yield();
  }
  EXPECT_EQ(sum, 999 * 1000 / 2);
  EXPECT_NEAR(product, std::pow(1.001, 1000), 1e-9 * product);
  Finish();
}

TEST(StackSwitchTest, BothSidesKeepTheirStateAcrossSwitches) {
  Coroutine c;
  long caller_sum = 0;
  double caller_product = 1.0;
  current = &c;
  c.self.Make(c.stack.data(), c.stack.size(), &Counter);
  for (long k = 0; !c.finished; ++k) {
    c.caller.SwitchTo(c.self);
    if (c.finished) break;
    caller_sum += k;
    caller_product *= 0.999;
    ASSERT_EQ(c.yielded.back(), caller_sum);   // the k-th yield: 0 + 1 + ... + k
  }
  EXPECT_EQ(c.yielded.size(), 1000u);
  EXPECT_NEAR(caller_product, std::pow(0.999, 1000), 1e-9);
}

void UpwardRounding() {
  std::fesetround(FE_UPWARD);
  current->Yield();
  EXPECT_EQ(std::fegetround(), FE_UPWARD);   // its own, though the caller's is to nearest
  volatile double third = 1.0;
  third /= 3.0;
  EXPECT_GT(third * 3.0, 1.0);   // rounded up: 1/3 a little above a third
  Finish();
}

TEST(StackSwitchTest, EachSideKeepsItsRoundingMode) {
  ASSERT_EQ(std::fegetround(), FE_TONEAREST);
  Coroutine c;
  current = &c;
  c.self.Make(c.stack.data(), c.stack.size(), &UpwardRounding);
  c.caller.SwitchTo(c.self);
  EXPECT_EQ(std::fegetround(), FE_TONEAREST);
  while (!c.finished) c.caller.SwitchTo(c.self);
  EXPECT_EQ(std::fegetround(), FE_TONEAREST);
}

int Depth(int n) {   // a call chain of n frames, each with a kilobyte of its own
  volatile char frame[1024];
  frame[0] = static_cast<char>(n);
  if (n == 0) return frame[0];
  return Depth(n - 1) + 1 + frame[0] * 0;
}

void ThrowAndRecurse() {
  for (int i = 0; i < 3; ++i) {
    try {
      throw std::runtime_error("inside");
    } catch (const std::runtime_error& e) {
      EXPECT_STREQ(e.what(), "inside");
    }
    current->Yield();
  }
  EXPECT_EQ(Depth(2000), 2000);   // about 2 MB of the coroutine's 4 MB stack
  Finish();
}

TEST(StackSwitchTest, ExceptionsAndDeepCallsRunOnTheCoroutinesStack) {
  Coroutine c;
  RunToEnd(c, &ThrowAndRecurse);
  EXPECT_TRUE(c.finished);
}

}  // namespace
}  // namespace servobench
