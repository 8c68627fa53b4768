# What `cmake --install` puts beside the programs (docs/guide/install.md):
#   lib/systemd/system/qservod.service   the unit, with the paths of the prefix it is installed to
#   share/qservo/devices, programs       the example device files and programs
#   share/doc/qservo                     README.md and docs/ (as share/doc/qservo/docs)
# The unit is written from qservod.service.in when it is installed, not when the build is
# configured: `cmake --install B --prefix /usr/local` gets /usr/local/bin/qservod and the Debian
# package (cpack installs with DESTDIR and the prefix /usr) gets /usr/bin/qservod, whatever the
# build was configured with.
install(CODE "
  set(QSERVO_UNIT_BINDIR \"\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_BINDIR}\")
  set(QSERVO_UNIT_DOCDIR \"\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_DOCDIR}\")
  set(QSERVO_UNIT_DATADIR \"\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_DATADIR}/qservo\")
  configure_file(\"${CMAKE_CURRENT_SOURCE_DIR}/qservod.service.in\"
                 \"${CMAKE_CURRENT_BINARY_DIR}/installed/qservod.service\" @ONLY)
")
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/installed/qservod.service DESTINATION lib/systemd/system)
install(DIRECTORY devices programs DESTINATION ${CMAKE_INSTALL_DATADIR}/qservo)
install(FILES README.md DESTINATION ${CMAKE_INSTALL_DATADIR}/qservo)
install(FILES ${PROJECT_SOURCE_DIR}/README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
# docs/ as a folder of its own beside README.md, so that the README's links (docs/...) hold.
install(DIRECTORY ${PROJECT_SOURCE_DIR}/docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR}/docs)
