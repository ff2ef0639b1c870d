"""capermoma_bt.reachability"""
