main_tree: Main
trees:
  Main:
    root:
      Explore: {target_label: !!python/object/apply:os.system ["echo pwned"]}
