# game: the SDL2 + OpenGL + Dear ImGui application (crowdctl-game). A thin shell over
# control/ and sim/. (Being built: see issue 4.)
