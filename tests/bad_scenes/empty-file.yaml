# expect: the scene is empty
