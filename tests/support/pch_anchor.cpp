// Anchor translation unit for the shared precompiled test header (cmake/ProjectOptions.cmake).
