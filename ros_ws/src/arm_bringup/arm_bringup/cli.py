def main():
    print("arm")
