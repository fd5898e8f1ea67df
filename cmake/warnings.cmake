# skelpipe_warnings: an interface target every skelpipe target links, so flags are set once.
add_library(skelpipe_warnings INTERFACE)
target_compile_options(skelpipe_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                                                   -Wno-sign-conversion)
if(SKELPIPE_WERROR)
  target_compile_options(skelpipe_warnings INTERFACE -Werror)
endif()

if(SKELPIPE_SANITIZE)
  # Applied globally so that tests, the CLI and the library agree on the runtime.
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
  # GCC 12 with the sanitizers at -O1 reports -Wmaybe-uninitialized inside libstdc++'s <regex>
  # (std::function members of its NFA states), a known false positive; the optimised build
  # keeps the warning.
  target_compile_options(skelpipe_warnings INTERFACE -Wno-maybe-uninitialized)
endif()
