"""capermoma_bt.grasping"""
