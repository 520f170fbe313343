# expect: 1: the scene is empty
