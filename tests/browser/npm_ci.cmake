# ctest fixture: puppeteer-core into DIR/node_modules (the build folder, never the source tree),
# from SRC's package.json + package-lock.json. Skipped when DIR already holds that lock file's
# install; npm's cache (~/.npm) makes a re-install work offline.
file(SHA256 ${SRC}/package-lock.json lock_hash)
set(stamp ${DIR}/node_modules/.depthnav-lock-sha256)
if(EXISTS ${stamp})
  file(READ ${stamp} installed)
  if(installed STREQUAL lock_hash AND EXISTS ${DIR}/node_modules/puppeteer-core/package.json)
    message(STATUS "puppeteer-core: already installed in ${DIR}")
    return()
  endif()
endif()
file(MAKE_DIRECTORY ${DIR})
file(COPY_FILE ${SRC}/package.json ${DIR}/package.json)
file(COPY_FILE ${SRC}/package-lock.json ${DIR}/package-lock.json)
execute_process(COMMAND ${NPM} ci --prefix ${DIR} --no-audit --no-fund --prefer-offline
                        --loglevel=error
                WORKING_DIRECTORY ${DIR} RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "npm ci --prefix ${DIR} failed (${rc}): the browser tests need puppeteer-core "
                      "from the npm registry (or from ~/.npm's cache)")
endif()
file(WRITE ${stamp} ${lock_hash})
