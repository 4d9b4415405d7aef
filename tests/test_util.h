#pragma once
// Helpers shared by the test suites.

#include <string>

#include <gtest/gtest.h>

#include <Eigen/Core>

namespace servobench::testing {

inline std::string ModelsDir() { return SERVOBENCH_MODELS_DIR; }
inline std::string TestModelsDir() { return SERVOBENCH_TEST_MODELS_DIR; }

// EXPECT that two matrices agree entrywise within tol, printing both when they do not
#define EXPECT_MATRIX_NEAR(a, b, tol)                                                     \
  do {                                                                                    \
    const Eigen::MatrixXd a_ = (a), b_ = (b);                                             \
    ASSERT_EQ(a_.rows(), b_.rows());                                                      \
    ASSERT_EQ(a_.cols(), b_.cols());                                                      \
    EXPECT_LE((a_ - b_).cwiseAbs().maxCoeff(), (tol)) << "expected\n"                     \
                                                      << b_ << "\ngot\n" << a_;           \
  } while (0)

}  // namespace servobench::testing
